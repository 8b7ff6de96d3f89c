# Remaining wall time of a sweep in seconds, for the progress lines of experiments/run_sweep.sh
# and scripts/slurm_sweep.sh: 0 when every run has finished, "?" while no unfinished run has a
# measured pace yet.
#
#   awk -F'\t' -v slots=N [-v human=1] -f scripts/sweep_eta.awk  <  plan.tsv lines of the
#                                                                   jobs to do
# human=1 prints "~1h05m" / "~7m03s" / "?" instead of seconds.
#
# Columns used (chdqn sweep plan documents them): 3 env, 6 est_steps, 8 run_dirs (comma
# separated), 9 budget_episodes. A job is a population: its seeds train in lockstep, so it ends
# with its slowest run. For a run that has started, from its curve.csv:
#   pace      = wall_s / env_steps of its last line (seconds per lockstep step, resumes included)
#   projected = its step budget; or, for an episode budget, the steps so far plus the remaining
#               episodes at its recent episode length (mean of the last 20 episodes), capped at
#               est_steps - so the estimate follows a policy whose episodes grow as it learns.
#   left      = (projected - steps) * pace
# A job not started yet takes the mean pace and the mean projected/est_steps ratio of the
# started runs of its env (of all envs if none). The sweep then needs
#   max(longest job left, sum of jobs left / slots).
function lastlines(file, n,    line, k, i) {
  k = 0
  while ((getline line < file) > 0) {
    if (line ~ /^[0-9]+,/) { buf[k % n] = line; k++ }
  }
  close(file)
  got = k < n ? k : n
  for (i = 0; i < got; i++) recent[i] = buf[(k - got + i) % n]
  return got
}
function finished(dir,    line, done) {
  done = 0
  while ((getline line < (dir "/summary.json")) > 0) {
    if (line ~ /"status": "(completed|diverged)"/) done = 1
  }
  close(dir "/summary.json")
  return done
}
{
  env[NR] = $3; est[NR] = $6 + 0; eps[NR] = $9 + 0; ndirs[NR] = split($8, dirs, ",")
  left[NR] = 0; unstarted[NR] = 0
  for (d = 1; d <= ndirs[NR]; d++) {
    if (finished(dirs[d])) continue
    unfinished++
    got = lastlines(dirs[d] "/curve.csv", 20)
    if (got == 0) { unstarted[NR]++; continue }
    nf = split(recent[got - 1], f, ",")
    ep = f[1] + 0; steps = f[2] + 0; wall = f[nf] + 0
    if (steps <= 0 || wall <= 0) { unstarted[NR]++; continue }
    len = 0
    for (i = 0; i < got; i++) { split(recent[i], g, ","); len += g[5] }
    len /= got
    proj = est[NR]
    if (eps[NR] > 0) {
      proj = steps + (eps[NR] - ep) * len
      if (proj > est[NR]) proj = est[NR]
    }
    if (proj < steps) proj = steps
    pace = wall / steps
    l = (proj - steps) * pace
    if (l > left[NR]) left[NR] = l
    pace_sum[$3] += pace; ratio_sum[$3] += proj / est[NR]; n_env[$3]++
    pace_all += pace; ratio_all += proj / est[NR]; n_all++
  }
}
function show(seconds) {
  if (!human) return sprintf("%d", seconds + 0.5)
  seconds = int(seconds + 0.5)
  if (seconds >= 3600) return sprintf("~%dh%02dm", int(seconds / 3600), int(seconds % 3600 / 60))
  return sprintf("~%dm%02ds", int(seconds / 60), seconds % 60)
}
END {
  if (unfinished == 0) { print show(0); exit }
  if (n_all == 0) { print "?"; exit }
  total = 0; longest = 0
  for (j = 1; j <= NR; j++) {
    if (unstarted[j] > 0) {  # runs not started yet (finished runs count 0)
      e = env[j]
      pace = n_env[e] ? pace_sum[e] / n_env[e] : pace_all / n_all
      ratio = n_env[e] ? ratio_sum[e] / n_env[e] : ratio_all / n_all
      l = est[j] * ratio * pace
      if (l > left[j]) left[j] = l
    }
    total += left[j]
    if (left[j] > longest) longest = left[j]
  }
  if (slots < 1) slots = 1
  eta = total / slots
  if (longest > eta) eta = longest
  print show(eta)
}
