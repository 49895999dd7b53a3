#!/usr/bin/env bash
# Starts and stops a private roscore for the tests that talk to a live ROS
# master (ctest's fixture `roscore`, plugins/ros_bridge/tests/CMakeLists.txt)
# or for a user's session:
#   scripts/roscore.sh start DIR PORT   # roscore -p PORT, its logs and pid in DIR
#   scripts/roscore.sh stop DIR         # stops the one started in DIR
# `start` returns once the master answers (rostopic list), or fails after
# 60 s with the roscore's log. ROS_HOME and ROS_LOG_DIR are DIR, so that
# nothing is written to ~/.ros.
set -euo pipefail
cmd=${1:-}; dir=${2:-}
if [[ -z $cmd || -z $dir ]]; then
  echo "usage: $0 start DIR PORT | stop DIR" >&2; exit 2
fi
case $cmd in
  start)
    port=${3:?"start needs a PORT"}
    command -v roscore > /dev/null || {
      echo "roscore is not installed: sudo scripts/install_deps.sh all" >&2; exit 1; }
    mkdir -p "$dir"
    if [[ -f $dir/roscore.pid ]] && kill -0 "$(cat "$dir/roscore.pid")" 2> /dev/null; then
      "$0" stop "$dir"
    fi
    export ROS_HOME=$dir ROS_LOG_DIR=$dir/log ROS_MASTER_URI=http://127.0.0.1:$port
    # Its own session, so that stop ends rosmaster and rosout with it.
    setsid roscore -p "$port" > "$dir/roscore.log" 2>&1 < /dev/null &
    echo $! > "$dir/roscore.pid"
    for _ in $(seq 1 120); do
      if timeout 5 rostopic list > /dev/null 2>&1; then
        echo "roscore at $ROS_MASTER_URI (pid $(cat "$dir/roscore.pid"), logs in $dir)"
        exit 0
      fi
      if ! kill -0 "$(cat "$dir/roscore.pid")" 2> /dev/null; then
        echo "roscore exited:" >&2; cat "$dir/roscore.log" >&2; exit 1
      fi
      sleep 0.5
    done
    echo "roscore did not answer at $ROS_MASTER_URI within 60 s:" >&2
    cat "$dir/roscore.log" >&2
    "$0" stop "$dir" || true
    exit 1
    ;;
  stop)
    [[ -f $dir/roscore.pid ]] || { echo "no roscore started in $dir"; exit 0; }
    pid=$(cat "$dir/roscore.pid")
    if kill -0 "$pid" 2> /dev/null; then
      kill -INT -- "-$pid" 2> /dev/null || kill -INT "$pid" 2> /dev/null || true
      for _ in $(seq 1 40); do kill -0 "$pid" 2> /dev/null || break; sleep 0.25; done
      kill -KILL -- "-$pid" 2> /dev/null || true
    fi
    rm -f "$dir/roscore.pid"
    echo "roscore in $dir stopped"
    ;;
  *) echo "usage: $0 start DIR PORT | stop DIR" >&2; exit 2 ;;
esac
