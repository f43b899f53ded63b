if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size 1200,620 noenhanced font "Sans,11"
} else {
  set terminal png size 1200,620 noenhanced
}
set output "trajectories.png"
set multiplot layout 1,2
set size ratio -1
set xrange [-5:5]
set yrange [-5:5]
set xlabel "x (m)"
set ylabel "y (m)"
set grid
set key bottom right
set title "SAC success: main/sac_s1011, episode 0"
plot "trajectory_success_obstacles.dat" using 1:2:3 with circles fill transparent solid 0.35 lc rgb "#7f7f7f" title "obstacle", "trajectory_success_path.dat" using 1:2 with lines lw 2 lc rgb "#1f77b4" title "path", "trajectory_success_ends.dat" every ::0::0 using 1:2 with points pt 7 ps 2 lc rgb "#2ca02c" title "start", "trajectory_success_ends.dat" every ::1::1 using 1:2 with points pt 3 ps 2.5 lw 2 lc rgb "#000000" title "goal"
set title "SAC failure: main/sac_s123, episode 1"
plot "trajectory_failure_obstacles.dat" using 1:2:3 with circles fill transparent solid 0.35 lc rgb "#7f7f7f" title "obstacle", "trajectory_failure_path.dat" using 1:2 with lines lw 2 lc rgb "#d62728" title "path", "trajectory_failure_ends.dat" every ::0::0 using 1:2 with points pt 7 ps 2 lc rgb "#2ca02c" title "start", "trajectory_failure_ends.dat" every ::1::1 using 1:2 with points pt 3 ps 2.5 lw 2 lc rgb "#000000" title "goal"
unset multiplot
