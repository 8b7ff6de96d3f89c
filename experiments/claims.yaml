# Which claims file judges which sweep: scripts/report.py <root> without --paper looks up the
# sweep's name (the folder name of <root>, as experiments/run_sweep.sh writes it) here, so the
# report that run_sweep.sh writes at the end of a sweep judges the claims pre-declared for it.
# Paths are relative to this file. A sweep not listed gets `default`.
default: paper_results.yaml
sweeps:
  v2_tune: protocol_v2.yaml      # a tuning sweep: judges nothing, whatever the file
  v2: protocol_v2.yaml
  v2_shaping: protocol_v2.yaml
