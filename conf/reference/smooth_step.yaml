# y = start + (end - start)*(1 + tanh((t - t0)/width))/2
name: smooth_step
start: 0.0
end: 1.0
t0: 1.0
width: 0.5
