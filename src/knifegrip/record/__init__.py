"""record layer of knifegrip: what an episode leaves, readable without the episode.

Phase 1's per-tick time series (`episode_log`: `EpisodeLog`, `TimeSeries`, `load_timeseries`),
phase 2's log and its phases' notes (`grasp_log`), both in one time series (`grasp_timeseries`),
the judge's ground truth of the contact forces (`truth`), which links hold the knife
(`grasp_links`) and phase 2's metrics (`grasp_metrics`). Metrics take logs, arrays and names,
never a live episode; the layer imports `knifegrip.world`, `knifegrip.geometry` and the base.
"""
