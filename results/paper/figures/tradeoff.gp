if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size 1050,620 noenhanced font "Sans,11"
} else {
  set terminal png size 1050,620 noenhanced
}
set output "tradeoff.png"
set title "Energy/success trade-off (main runs)"
set xlabel "battery used (%, mean over the evaluation episodes of a run)"
set ylabel "success rate (%)"
set grid
set key outside right top
set xrange [0:*]
set yrange [-5:108]
plot "tradeoff_sac_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#1f77b4" notitle, "tradeoff_sac_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#1f77b4" title "SAC (5 runs)", "tradeoff_td3_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#9467bd" notitle, "tradeoff_td3_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#9467bd" title "TD3 (5 runs)", "tradeoff_ppo_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#2ca02c" notitle, "tradeoff_ppo_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#2ca02c" title "PPO (5 runs)", "tradeoff_dqn_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#d62728" notitle, "tradeoff_dqn_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#d62728" title "DQN (5 runs)", "tradeoff_astar_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#4d4d4d" notitle, "tradeoff_astar_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#4d4d4d" title "A*+P (5 runs)", "tradeoff_paper.dat" using 2:4 with points pt 4 ps 2 lw 2 lc rgb "#000000" title "the paper's claimed means", "tradeoff_paper.dat" using 2:4:1 with labels offset 0,1.3 font ",9" notitle
