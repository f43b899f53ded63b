if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size 1000,560 noenhanced font "Sans,11"
} else {
  set terminal png size 1000,560 noenhanced
}
set output "sample_efficiency_curves_battery.png"
set title "Battery used at the learning-curve evaluations"
set xlabel "training steps (thousands)"
set ylabel "battery used (%)"
set grid
set key outside right top
set yrange [-2:102]
plot "sample_efficiency_curves_battery_sac.dat" using ($1/1000):5:6 with filledcurves fill transparent solid 0.15 noborder lc rgb "#1f77b4" notitle, "sample_efficiency_curves_battery_redq.dat" using ($1/1000):5:6 with filledcurves fill transparent solid 0.15 noborder lc rgb "#ff7f0e" notitle, "sample_efficiency_curves_battery_crossq.dat" using ($1/1000):5:6 with filledcurves fill transparent solid 0.15 noborder lc rgb "#8c564b" notitle, "sample_efficiency_curves_battery_sac_seeds.dat" using ($1/1000):2 with lines lw 0.8 lc rgb "#1f77b4" notitle, "sample_efficiency_curves_battery_redq_seeds.dat" using ($1/1000):2 with lines lw 0.8 lc rgb "#ff7f0e" notitle, "sample_efficiency_curves_battery_crossq_seeds.dat" using ($1/1000):2 with lines lw 0.8 lc rgb "#8c564b" notitle, "sample_efficiency_curves_battery_sac.dat" using ($1/1000):2 with lines lw 3 lc rgb "#1f77b4" title "SAC (5 seeds)", "sample_efficiency_curves_battery_redq.dat" using ($1/1000):2 with lines lw 3 lc rgb "#ff7f0e" title "REDQ (5 seeds)", "sample_efficiency_curves_battery_crossq.dat" using ($1/1000):2 with lines lw 3 lc rgb "#8c564b" title "CrossQ (5 seeds)"
