#!/usr/bin/env bash
# Memory soak of the replay server and the live navigation session on loopback
# (Docs/BadInput.md "Soak"):
#   Testing/Soak/run-soak.sh MTFN MINUTES WORKDIR [PORT]
# MTFN is a built mtfn executable. The session is the benchmark's: the torso phantom, a needle
# moving for 6 s, X-ray shots at 0 s (AP) and 3 s (LAO 8) on a 1017² monitor; the server loops
# it, so the navigation sees a new shot every 3 s and re-registers (warm) each time for the whole
# run. Every 10 s the resident set size of both processes goes to WORKDIR/rss.txt
# (seconds, serve KiB, navigate KiB); the summary at the end compares the first and the last
# third of the run after a 60 s warm-up. Exit 1 when a process died (navigate exit 4, flags
# raised during the run, is not a failure here: memory is what is measured).
# MTFN_SOAK_RECORD=1 also records everything received (--record WORKDIR/navigation/recording.igs.mha:
# about 0.4 GB a minute of disk at 1017² and 10 fps).
set -uo pipefail
mtfn=$(readlink -f "$1")
minutes=$2
work=$3
port=${4:-18978}
mkdir -p "$work" && cd "$work" || exit 2

[ -f session/session.igs.mha ] ||
  "$mtfn" simulate-session --out session --duration 6 --shots 0 3 --threads 1 >simulate.log 2>&1 ||
  { echo "simulate-session failed: see $work/simulate.log" >&2; exit 2; }

"$mtfn" serve session/session.igs.mha --port "$port" --loop >serve.log 2>&1 &
serve=$!
sleep 1
"$mtfn" navigate --port "$port" --ct session/ct.nrrd --frame session/frame.json --carm session/carm.json \
  --calibration session/TrackerToFG.json --init session/init.json --target 0 0 0 --monitor-gamma 0.25 \
  --truth session/session.json --duration $((60 * minutes)) --overlay-every 60 --out navigation \
  ${MTFN_SOAK_RECORD:+--record navigation/recording.igs.mha} --json >navigate.json 2>navigate.log &
nav=$!

rss() { awk '/VmRSS/{print $2}' "/proc/$1/status" 2>/dev/null || echo -; }
t0=$(date +%s)
: >rss.txt
while kill -0 "$nav" 2>/dev/null; do
  echo "$(($(date +%s) - t0)) $(rss "$serve") $(rss "$nav")" >>rss.txt
  sleep 10
done
wait "$nav"
navrc=$?
kill -0 "$serve" 2>/dev/null
servealive=$?
kill "$serve" 2>/dev/null
wait "$serve" 2>/dev/null
if [ $navrc -ne 0 ] && [ $navrc -ne 4 ]; then
  echo "navigate exited with $navrc:" >&2
  tail -5 navigate.log >&2
fi

awk -v total=$((60 * minutes)) -v navrc=$navrc -v servealive=$servealive '
  $2 != "-" && $3 != "-" && $1 >= 60 { n++; t[n] = $1; s[n] = $2; v[n] = $3 }
  END {
    if (n < 3) { print "too few samples after the 60 s warm-up"; exit 1 }
    third = int(n / 3); if (third < 1) third = 1
    for (i = 1; i <= third; i++) { s1 += s[i]; v1 += v[i] }
    for (i = n - third + 1; i <= n; i++) { s2 += s[i]; v2 += v[i] }
    smax = 0; vmax = 0
    for (i = 1; i <= n; i++) { if (s[i] > smax) smax = s[i]; if (v[i] > vmax) vmax = v[i] }
    printf "samples %d from %d s to %d s (run %d s); navigate exit %d; serve %s at the end\n", n, t[1], t[n], total, navrc, servealive == 0 ? "alive" : "DEAD"
    printf "serve    RSS MB: first third %.1f, last third %.1f, max %.1f\n", s1 / third / 1024, s2 / third / 1024, smax / 1024
    printf "navigate RSS MB: first third %.1f, last third %.1f, max %.1f\n", v1 / third / 1024, v2 / third / 1024, vmax / 1024
    if ((navrc != 0 && navrc != 4) || servealive != 0) exit 1
  }' rss.txt
