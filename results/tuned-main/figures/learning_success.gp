if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size 900,560 noenhanced font "Sans,11"
} else {
  set terminal png size 900,560 noenhanced
}
set output "learning_success.png"
set title "Learning curves"
set xlabel "training steps (thousands)"
set ylabel "success rate (%)"
set grid
set key top left
set yrange [-3:103]
plot "learning_success_sac.dat" using ($1/1000):($2-$3):($2+$3) with filledcurves fill transparent solid 0.2 noborder lc rgb "#1f77b4" notitle, "learning_success_td3.dat" using ($1/1000):($2-$3):($2+$3) with filledcurves fill transparent solid 0.2 noborder lc rgb "#9467bd" notitle, "learning_success_ppo.dat" using ($1/1000):($2-$3):($2+$3) with filledcurves fill transparent solid 0.2 noborder lc rgb "#2ca02c" notitle, "learning_success_sac.dat" using ($1/1000):2 with lines lw 2 lc rgb "#1f77b4" title "SAC (5 seeds)", "learning_success_td3.dat" using ($1/1000):2 with lines lw 2 lc rgb "#9467bd" title "TD3 (5 seeds)", "learning_success_ppo.dat" using ($1/1000):2 with lines lw 2 lc rgb "#2ca02c" title "PPO (5 seeds)"
