"""Reading run dirs back: report, seed and plant tables, figures, plots."""
