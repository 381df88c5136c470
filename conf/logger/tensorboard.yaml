enabled: true
figures: true          # closed-loop and generalisation plots as images at each evaluation
figure_every: 1        # ... the periodic closed-loop images at every Nth evaluation only (and the last)
