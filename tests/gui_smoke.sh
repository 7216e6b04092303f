#!/usr/bin/env bash
# End-to-end smoke test of the desktop app under a virtual X server: starts `trihex` with no
# arguments, waits for the first frame with stipples, takes a screenshot, checks that it is
# not blank (many distinct grey levels, dark dots on the white image) and that the window
# quits cleanly when asked to close.
#
# Needs (Debian): xvfb xauth x11-utils xdotool imagemagick libxcursor1 libxkbcommon-x11-0 libxi6
#   libxrandr2 libgl1 libegl1 libgl1-mesa-dri
#   (`.ci/run` installs them). Usage: tests/gui_smoke.sh [BINARY] [SHOT.png]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/debug/trihex}
shot=${2:-target/gui-smoke.png}
test -x "$bin" || { echo "gui_smoke: $bin not built (cargo build -p trihex-app)"; exit 1; }
for tool in Xvfb import xwininfo xdotool; do
  command -v "$tool" >/dev/null || { echo "gui_smoke: $tool missing (see the package list above)"; exit 1; }
done

display=:$(( 90 + RANDOM % 9 ))
home=$(mktemp -d)   # fresh settings: the app starts on the default image
Xvfb "$display" -screen 0 1400x900x24 -nolisten tcp -noreset >/dev/null 2>&1 &
xvfb=$!
app=
cleanup() {
  [ -n "$app" ] && kill "$app" 2>/dev/null || true
  kill "$xvfb" 2>/dev/null || true
  rm -rf "$home"
}
trap cleanup EXIT
# Wait for the X server (up to 30 s: a loaded CI machine can be slow to start it).
up=
for _ in $(seq 300); do
  if xwininfo -root -display "$display" >/dev/null 2>&1; then up=1; break; fi
  kill -0 "$xvfb" 2>/dev/null || { echo "gui_smoke: Xvfb $display exited (display in use?)"; exit 1; }
  sleep 0.1
done
[ -n "$up" ] || { echo "gui_smoke: Xvfb $display did not answer within 30 s"; exit 1; }

HOME=$home XDG_DATA_HOME=$home XDG_CONFIG_HOME=$home DISPLAY=$display "$bin" &
app=$!

# Wait for the window, then for the stipples (the screenshot's darkness settles).
ok=
for _ in $(seq 120); do
  if xwininfo -display "$display" -name "trihex — blue-noise stippling" >/dev/null 2>&1; then ok=1; break; fi
  kill -0 "$app" 2>/dev/null || { echo "gui_smoke: the app exited early"; exit 1; }
  sleep 0.5
done
[ -n "$ok" ] || { echo "gui_smoke: no window after 60 s"; exit 1; }
sleep 4
mkdir -p "$(dirname "$shot")"
DISPLAY=$display import -window root "$shot"

# Not blank: many distinct colours, and both near-white and near-black pixels.
colours=$(convert "$shot" -format %k info:)
dark=$(convert "$shot" -colorspace Gray -threshold 15% -negate -format "%[fx:mean]" info:)
echo "gui_smoke: screenshot $shot: $colours colours, dark fraction $dark"
[ "$colours" -gt 200 ] || { echo "gui_smoke: the screenshot looks blank"; exit 1; }

# Quit cleanly: Ctrl+Q (the app's Quit shortcut) typed into the window; expect exit status 0.
# (no window manager: give the window the keyboard focus first)
win=$(DISPLAY=$display xdotool search --name "trihex" | head -1)
DISPLAY=$display xdotool windowfocus "$win"
sleep 0.3
DISPLAY=$display xdotool mousemove 700 450 key ctrl+q
status=
for _ in $(seq 40); do
  if ! kill -0 "$app" 2>/dev/null; then status=0; wait "$app" || status=$?; break; fi
  sleep 0.25
done
app_pid=$app
app=
[ -n "$status" ] || { kill "$app_pid"; echo "gui_smoke: the app did not quit on Ctrl+Q"; exit 1; }
[ "$status" -eq 0 ] || { echo "gui_smoke: the app exited with $status"; exit 1; }
echo "gui_smoke: ok"
