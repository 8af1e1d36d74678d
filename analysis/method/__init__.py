"""The method: calibration (eqs. 1-6), rotation comparisons (eqs. 11-16), Figure 5 segmentation, correlations (eqs. 7-10) and bout finding in unlabelled recordings."""
