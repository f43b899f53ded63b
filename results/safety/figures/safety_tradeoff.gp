if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size 1700,640 noenhanced font "Sans,11"
} else {
  set terminal png size 1700,640 noenhanced
}
set output "safety_tradeoff.png"
set multiplot layout 1,2 title "Safety variants: battery, success and crashes (dashed: the goal's bounds)"
set xlabel "battery used (%, mean over a run's evaluation episodes)"
set grid
set xrange [0:*]
set arrow 1 from 16.4673992, graph 0 to 16.4673992, graph 1 nohead dt 2 lc rgb "#555555"
set arrow 2 from graph 0, first 99 to graph 1, first 99 nohead dt 2 lc rgb "#555555"
set title "success (squares: with the shield)"
set ylabel "success rate (%)"
set key off
set yrange [-5:108]
plot "safety_sac-tuned_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#1f77b4" notitle, "safety_sac-tuned_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#1f77b4" notitle, "safety_sac-tuned_shield_runs.dat" using 1:2 with points pt 5 ps 0.9 lc rgb "#17becf" notitle, "safety_sac-tuned_shield_mean.dat" using 1:3:2:4 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#17becf" notitle, "safety_sac-tuned-lag_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#ff7f0e" notitle, "safety_sac-tuned-lag_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#ff7f0e" notitle, "safety_sac-tuned-lag_shield_runs.dat" using 1:2 with points pt 5 ps 0.9 lc rgb "#d62728" notitle, "safety_sac-tuned-lag_shield_mean.dat" using 1:3:2:4 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#d62728" notitle, "safety_ppo-tuned_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#2ca02c" notitle, "safety_ppo-tuned_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#2ca02c" notitle, "safety_ppo-tuned_shield_runs.dat" using 1:2 with points pt 5 ps 0.9 lc rgb "#98df8a" notitle, "safety_ppo-tuned_shield_mean.dat" using 1:3:2:4 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#98df8a" notitle, "safety_ppo-tuned-lag_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#8c564b" notitle, "safety_ppo-tuned-lag_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#8c564b" notitle, "safety_ppo-tuned-lag_shield_runs.dat" using 1:2 with points pt 5 ps 0.9 lc rgb "#e377c2" notitle, "safety_ppo-tuned-lag_shield_mean.dat" using 1:3:2:4 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#e377c2" notitle, "safety_astar_runs.dat" using 1:2 with points pt 7 ps 0.9 lc rgb "#9467bd" notitle, "safety_astar_mean.dat" using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#9467bd" notitle
set xrange [0:GPVAL_X_MAX]
unset arrow 2
set arrow 2 from graph 0, first 1 to graph 1, first 1 nohead dt 2 lc rgb "#555555"
set title "crashes"
set ylabel "crashes (% of episodes ended by a collision or out of bounds)"
set key outside right top
set yrange [-1:*]
plot "safety_sac-tuned_runs.dat" using 1:3 with points pt 7 ps 0.9 lc rgb "#1f77b4" notitle, "safety_sac-tuned_mean.dat" using 1:5:2:6 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#1f77b4" title "SAC (tuned) (5 runs)", "safety_sac-tuned_shield_runs.dat" using 1:3 with points pt 5 ps 0.9 lc rgb "#17becf" notitle, "safety_sac-tuned_shield_mean.dat" using 1:5:2:6 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#17becf" title "SAC (tuned) + shield (5 runs)", "safety_sac-tuned-lag_runs.dat" using 1:3 with points pt 7 ps 0.9 lc rgb "#ff7f0e" notitle, "safety_sac-tuned-lag_mean.dat" using 1:5:2:6 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#ff7f0e" title "SAC-Lag (tuned-lag) (5 runs)", "safety_sac-tuned-lag_shield_runs.dat" using 1:3 with points pt 5 ps 0.9 lc rgb "#d62728" notitle, "safety_sac-tuned-lag_shield_mean.dat" using 1:5:2:6 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#d62728" title "SAC-Lag (tuned-lag) + shield (5 runs)", "safety_ppo-tuned_runs.dat" using 1:3 with points pt 7 ps 0.9 lc rgb "#2ca02c" notitle, "safety_ppo-tuned_mean.dat" using 1:5:2:6 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#2ca02c" title "PPO (tuned) (5 runs)", "safety_ppo-tuned_shield_runs.dat" using 1:3 with points pt 5 ps 0.9 lc rgb "#98df8a" notitle, "safety_ppo-tuned_shield_mean.dat" using 1:5:2:6 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#98df8a" title "PPO (tuned) + shield (5 runs)", "safety_ppo-tuned-lag_runs.dat" using 1:3 with points pt 7 ps 0.9 lc rgb "#8c564b" notitle, "safety_ppo-tuned-lag_mean.dat" using 1:5:2:6 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#8c564b" title "PPO-Lag (tuned-lag) (5 runs)", "safety_ppo-tuned-lag_shield_runs.dat" using 1:3 with points pt 5 ps 0.9 lc rgb "#e377c2" notitle, "safety_ppo-tuned-lag_shield_mean.dat" using 1:5:2:6 with xyerrorbars pt 5 ps 2.2 lw 2 lc rgb "#e377c2" title "PPO-Lag (tuned-lag) + shield (5 runs)", "safety_astar_runs.dat" using 1:3 with points pt 7 ps 0.9 lc rgb "#9467bd" notitle, "safety_astar_mean.dat" using 1:5:2:6 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb "#9467bd" title "A*+P (5 runs)"
unset multiplot
