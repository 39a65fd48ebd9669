"""report layer of knifegrip: plots and summaries of a finished episode, from its saved files.

Imports any layer below it. Plots use `matplotlib.figure.Figure` with the Agg canvas directly,
never pyplot, so they need no display and touch no global matplotlib state.
"""
