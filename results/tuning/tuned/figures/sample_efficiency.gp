if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size 1200,560 noenhanced font "Sans,11"
} else {
  set terminal png size 1200,560 noenhanced
}
set output "sample_efficiency.png"
set multiplot layout 1,2
set style data histograms
set style histogram errorbars gap 2 lw 1.5
set style fill solid 0.7 border -1
set grid ytics
unset key
set title "(a) steps to 50% success"
set ylabel "training steps"
set yrange [0:*]
plot "efficiency_steps.dat" using 2:3:xtic(1) lc rgb "#1f77b4"
set title "(b) normalised AUC of success"
set ylabel "AUC"
set yrange [0:*]
plot "efficiency_auc.dat" using 2:3:xtic(1) lc rgb "#2ca02c"
unset multiplot
