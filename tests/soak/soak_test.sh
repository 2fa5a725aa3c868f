#!/usr/bin/env bash
# Soak test: a cell's program started again each time it completes, for SECONDS of drive time with
# the recorder on (small disk budget so that rotation and deletion happen). Checks:
#   - the run ends by its duration (no safety stop, no service lost, no restart);
#   - no slack on any cable, and with CDPR_SOAK_TENSION_BOUNDS=1 every tension (truth) within the
#     cell file's [tension.min_n, tension.max_n] over the run (ROWC);
#   - no memory growth: every service's RSS at the end is within max(4 MiB, 5 %) of its RSS after
#     the warm-up (60 s, or a tenth of a short run);
#   - realtime pacing only: no slipped drive cycles (cdpr-sim's strict clock), compute overruns
#     (cycles whose compute time exceeded the period, from ServiceStatus) below 0.1 % of the cycles
#     of every service; paced pacing (the default of deploy/run) waits out the machine's stalls,
#     whose count and longest duration are printed;
#   - the recordings never exceed their budget (+ one file being written).
# With TIMER_JITTER (tests/latency/timer_jitter) it runs beside the cell at the simulator's priority
# and the summary says how late this machine woke a waiting thread meanwhile: a machine that stalls
# threads longer than the 10 ms DriveCommand deadline cannot hold strict realtime, whatever the
# services do.
# Usage: soak_test.sh CDPR_LAUNCH WORK_DIR [SECONDS [TIMER_JITTER]]   (CDPR_SOAK_SECONDS overrides SECONDS)
# Environment: CDPR_SOAK_CELL (rowc), CDPR_SOAK_PROGRAM (rowc-cleaning), CDPR_SOAK_LOAD (none),
#   CDPR_SOAK_PACING (realtime | paced; default realtime), CDPR_SOAK_RT_PRIORITY (realtime: the
#   --rt-priority of the cell, default 50, 0 for normal scheduling), CDPR_SOAK_TENSION_BOUNDS (0/1).
set -euo pipefail
launch=$1
work=$2
seconds=${CDPR_SOAK_SECONDS:-${3:-600}}
timer_jitter=${4:-}
rt_priority=${CDPR_SOAK_RT_PRIORITY:-50}   # SCHED_FIFO of the loop services (0: normal scheduling)
cell=${CDPR_SOAK_CELL:-rowc}
program=${CDPR_SOAK_PROGRAM:-rowc-cleaning}
load=${CDPR_SOAK_LOAD:-}
pacing=${CDPR_SOAK_PACING:-realtime}
tension_bounds=${CDPR_SOAK_TENSION_BOUNDS:-0}
cell_file="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/deploy/cells/$cell.textproto"
budget_mb=64
file_mb=16

run_dir="$work/soak-run-$$"
rm -rf "$run_dir"
mkdir -p "$run_dir"
domain=$((150 + $$ % 80))
partition="soak-$$"
samples="$run_dir/rss.tsv"

echo "soak: $cell $program${load:+ with $load}, $pacing, ${seconds} s, recorder budget ${budget_mb} MiB, run dir $run_dir"
options=(--"$pacing")
[[ "$pacing" == realtime ]] && ((rt_priority > 0)) && options+=(--rt-priority "$rt_priority")
[[ -n "$load" ]] && options+=(--load "$load")
"$launch" "$cell" "${options[@]}" --headless --program "$program" --repeat --duration "$seconds" \
  --record --record-max-total-mb "$budget_mb" --record-max-file-mb "$file_mb" \
  --run-dir "$run_dir" --report "$run_dir/report.json" --domain "$domain" --partition "$partition" \
  >"$run_dir/launcher.out" 2>&1 &
launcher=$!
jitter=
if [[ -n "$timer_jitter" ]]; then
  "$timer_jitter" --duration "$((seconds + 30))" --rt-priority "$rt_priority" --json "$run_dir/jitter.json" >"$run_dir/jitter.out" 2>&1 &
  jitter=$!
fi
cleanup() {
  [[ -n "$jitter" ]] && kill "$jitter" 2>/dev/null || true
  if kill -0 "$launcher" 2>/dev/null; then
    kill -INT "$launcher" 2>/dev/null || true
    for _ in $(seq 1 100); do kill -0 "$launcher" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$launcher" 2>/dev/null || true
  fi
}
trap cleanup EXIT

# The services of this run: every process whose command line names our partition.
service_pids() {
  local pid
  for pid in $(pgrep -f -- "--partition $partition" || true); do
    [[ "$pid" == "$launcher" ]] && continue
    local exe
    exe=$(basename "$(readlink "/proc/$pid/exe" 2>/dev/null || echo unknown)")
    [[ "$exe" == cdpr-* ]] && echo "$pid $exe"
  done
}
rss_kib() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }

warmup=$((seconds / 10 < 60 ? seconds / 10 : 60))
# Wall-clock bound: drive time + start-up and stop margin. Paced, a loaded machine slows the drive
# clock (measured: a real-time factor of 0.56 at a load of 12-15 on 2 cores, with no stop), so the
# bound allows a factor down to 0.25; the factor reached is in the summary.
wall_bound=$((seconds + 180))
[[ "$pacing" == paced ]] && wall_bound=$((4 * seconds + 180))
deadline=$((SECONDS + wall_bound))
start_wall=$SECONDS
max_disk=0
printf 'wall_s\tpid\tservice\trss_kib\n' >"$samples"
while kill -0 "$launcher" 2>/dev/null; do
  if ((SECONDS > deadline)); then
    echo "soak: FAIL: the run did not end within $wall_bound s of wall time"
    exit 1
  fi
  elapsed=$((SECONDS - start_wall))
  if ((elapsed >= warmup)); then
    while read -r pid exe; do
      [[ -z "$pid" ]] && continue
      printf '%s\t%s\t%s\t%s\n' "$elapsed" "$pid" "$exe" "$(rss_kib "$pid")" >>"$samples"
    done < <(service_pids)
  fi
  if [[ -d "$run_dir/recordings" ]]; then
    disk=$(du -sb "$run_dir/recordings" | cut -f1)
    ((disk > max_disk)) && max_disk=$disk
  fi
  sleep 5
done
set +e
wait "$launcher"
status=$?
set -e
trap - EXIT
# timer_jitter writes its figures when it ends: stop it (SIGINT is not handled: let it run out, bounded).
if [[ -n "$jitter" ]]; then
  kill -0 "$jitter" 2>/dev/null && kill -TERM "$jitter" 2>/dev/null || true
  wait "$jitter" 2>/dev/null || true
fi
echo "soak: launcher exit status $status"
tail -n 3 "$run_dir/launcher.out"

python3 - "$run_dir" "$samples" "$max_disk" "$budget_mb" "$file_mb" "$status" "$pacing" "$tension_bounds" "$cell_file" <<'EOF'
import json, re, sys, glob, os
run_dir, samples, max_disk, budget_mb, file_mb, status = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
pacing, tension_bounds, cell_file = sys.argv[7], sys.argv[8] == "1", sys.argv[9]
failures = []
report = json.load(open(os.path.join(run_dir, "report.json")))
print(f"soak: end reason '{report['end_reason']}', drive time {report['drive_time_s']:.1f} s, "
      f"realtime factor {report['realtime_factor']:.3f}, program runs {report['program_runs']}")
if status != 0 or not report["completed"] or report["end_reason"] != "duration reached":
    failures.append(f"the run did not end by its duration: exit {status}, end reason '{report['end_reason']}'")
# Safety: only the power-on interlock (STOPPED, then NORMAL) may appear.
events = report["safety_events"]
normal_seen = False
for e in events:
    # The STO of the services' shutdown after the duration is the end of the run, not a stop.
    if e["time_s"] >= report["drive_time_s"] and "safety supervision was shut down" in e["text"]:
        continue
    if e["text"].startswith("NORMAL"):
        normal_seen = True
    elif normal_seen:
        failures.append(f"safety event at {e['time_s']:.2f} s: {e['text']}")
if not normal_seen:
    failures.append("the cell never reached NORMAL")
# Cables: no slack; within the cell's tension bounds where asked (report: truth over the window).
tensions = report["tension_n"]
print(f"soak: tensions {min(tensions['min']):.1f} .. {max(tensions['max']):.1f} N, slack {tensions['any_slack']}, "
      f"window {report.get('window_cycles', 0)} cycles")
if tensions["any_slack"]:
    failures.append("a cable went slack")
if tension_bounds:
    text = open(cell_file).read()
    block = re.search(r"^tension \{(.*?)^\}", text, re.S | re.M).group(1)
    t_min = float(re.search(r"min_n:\s*([0-9.]+)", block).group(1))
    t_max = float(re.search(r"max_n:\s*([0-9.]+)", block).group(1))
    if min(tensions["min"]) < t_min or max(tensions["max"]) > t_max:
        failures.append(f"tensions {min(tensions['min']):.1f} .. {max(tensions['max']):.1f} N outside [{t_min}, {t_max}] N")
pace = report.get("pacing", {})
if pace:
    print(f"soak: pacing: recent real-time factor {pace['recent_realtime_factor']:.3f}, {pace['stalls']} stalls waited out, "
          f"longest {pace['longest_stall_ms']:.1f} ms")
# Deadlines: slipped drive cycles (sim log) and compute overruns (ServiceStatus).
sim_log = open(os.path.join(run_dir, "sim.stderr.log")).read()
m = re.findall(r"(\d+) slipped cycles", sim_log)
slipped = int(m[-1]) if m else None
print(f"soak: slipped drive cycles {slipped}")
if slipped is None:
    failures.append("cdpr-sim's final line (slipped cycles) is missing")
elif slipped != 0 and pacing == "realtime":
    failures.append(f"{slipped} drive cycles slipped")
for name, f in sorted(report["services"].items()):
    if f["cycles"] == 0:
        continue
    share = f["missed_deadlines"] / f["cycles"]
    print(f"soak: {name:11s} cycles {f['cycles']:7d}  overruns {f['missed_deadlines']:4d} ({100*share:.3f} %)  "
          f"compute p50 {f['compute_p50_us']:7.1f} us  p99 {f['compute_p99_us']:7.1f} us  max {f['compute_max_us']:8.1f} us  starts {f['starts']}")
    if share > 0.001 and pacing == "realtime":
        failures.append(f"{name}: {f['missed_deadlines']} of {f['cycles']} cycles over the period (> 0.1 %)")
    if f["starts"] != 1:
        failures.append(f"{name}: {f['starts']} processes seen (a restart)")
# Memory: RSS after the warm-up against the end, per process.
first, last = {}, {}
for line in open(samples).read().splitlines()[1:]:
    t, pid, exe, rss = line.split("\t")
    key = (pid, exe)
    first.setdefault(key, int(rss))
    last[key] = int(rss)
if not first:
    failures.append("no RSS sample taken")
for key in sorted(first, key=lambda k: k[1]):
    growth = last[key] - first[key]
    limit = max(4096, first[key] // 20)
    print(f"soak: {key[1]:17s} RSS {first[key]/1024:7.1f} MiB -> {last[key]/1024:7.1f} MiB ({growth:+d} KiB, limit {limit} KiB)")
    if growth > limit:
        failures.append(f"{key[1]}: RSS grew by {growth} KiB (limit {limit} KiB)")
# Disk: the recordings stay inside the budget (+ the file being written).
files = glob.glob(os.path.join(run_dir, "recordings", "*.mcap"))
print(f"soak: recordings peak {max_disk/2**20:.1f} MiB, budget {budget_mb} MiB, {len(files)} files at the end")
if not files:
    failures.append("no recording written")
if max_disk > (budget_mb + file_mb) * 2**20:
    failures.append(f"recordings reached {max_disk} bytes, budget {budget_mb} MiB + one {file_mb} MiB file")
jitter_file = os.path.join(run_dir, "jitter.json")
if os.path.exists(jitter_file):
    j = json.load(open(jitter_file))
    over = sum(c["over_10ms"] for c in j["cpus"])
    policy = f"SCHED_FIFO {j['rt_priority']}" if j["rt_priority"] > 0 else "normal scheduling"
    print(f"soak: this machine meanwhile (timer_jitter, {policy}, every CPU): a waiting thread "
          f"woke up to {j['max_us']/1000:.1f} ms late, {over} times over 10 ms, "
          f"{j['machine_stalls_over_1ms']} stalls of every CPU at once over 1 ms (longest {j['machine_stall_max_ms']:.1f} ms)")
    if failures and over > 0:
        print("soak: the machine stalled threads for longer than the 10 ms DriveCommand deadline: "
              "a realtime cell cannot hold it here, whatever the services do")
for f in failures:
    print("soak: FAIL:", f)
sys.exit(1 if failures else 0)
EOF
