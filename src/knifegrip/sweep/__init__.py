"""Parameter sweeps: a sweep file expanded into scenarios, run on a local pool or Ray, stored in
SQLite (`knifegrip sweep`), and summarised into tables and heat maps (`knifegrip summarize`).

Modules: `spec` (the sweep file), `plan` (scenarios and run ids), `worker` (one run), `local_pool`
and `ray_backend` (back-ends), `store` (the database), `progress`, `runner`; `results` (the
database as a table), `wilson`, `tables`, `heatmap`, `summary` (the summary's files).
"""
