enabled: true
figures: true          # closed-loop and generalisation plots as images at each evaluation
