#!/usr/bin/env bash
# Smoke test of an installed dexter_drake (a wheel in its own venv), run from outside the checkout:
#
#   .ci/smoke.sh VENV [--unprivileged] [--inspect]
#
# VENV holds dexter_drake installed from its wheel. Each CLI command runs in a fresh folder under
# the system's temporary directory: hold (0.5 s), diagram, read (a PNG from the repository),
# table1, and a short end-to-end run: one seeded grasp trial (fig5 --trials 1), or with --inspect
# the whole inspection (localize, grasp, condition, read; minutes).
# --unprivileged runs every command as user nobody (uid 65534) with HOME=/nonexistent and no
# cache folder it can write; VENV must then be readable, and not writable, by that user (the
# package installed read-only). As root, the run proves nothing about permissions otherwise.
set -euo pipefail

venv="$(cd "${1:?usage: .ci/smoke.sh VENV [--unprivileged] [--inspect]}" && pwd)"
shift
unprivileged=0 inspect=0
for arg in "$@"; do
  case "$arg" in
    --unprivileged) unprivileged=1 ;;
    --inspect) inspect=1 ;;
    *) echo "smoke.sh: unknown option $arg" >&2; exit 2 ;;
  esac
done
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d "${TMPDIR:-/tmp}/dexter_drake_smoke.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cp "$repo/tests/data/robot_seed1_manipulable_left.png" "$work/label.png"
chmod 755 "$work" && chmod 644 "$work/label.png"

if [ "$unprivileged" = 1 ]; then
  chown 65534:65534 "$work"
  # A clean environment: no cache variables, a home that does not exist, PATH without the venv.
  as_user=(setpriv --reuid=65534 --regid=65534 --clear-groups
           env -i PATH=/usr/bin:/bin HOME=/nonexistent LANG=C.UTF-8)
  if ! "${as_user[@]}" "$venv/bin/python" -c pass 2>/dev/null; then
    echo "smoke.sh: nobody cannot run $venv/bin/python (is its base interpreter private?)" >&2; exit 1
  fi
  if "${as_user[@]}" sh -c "test -w '$venv/lib'"; then
    echo "smoke.sh: $venv is writable by nobody; the read-only case is not tested" >&2; exit 1
  fi
  who="nobody (uid 65534), HOME=/nonexistent"
else
  as_user=(env -u PYTHONPATH)
  who="$(id -un)"
fi
cli="$venv/bin/dexter-drake"
case "$work" in "$repo"/*) echo "smoke.sh: $work is inside the checkout" >&2; exit 1 ;; esac
# -I: neither the current folder (perhaps the checkout) nor PYTHONPATH on sys.path.
installed="$("$venv/bin/python" -I -c 'import dexter_drake as d; print(d.__file__)')"
case "$installed" in
  "$venv"/*) ;;
  *) echo "smoke.sh: dexter_drake comes from $installed, not from $venv" >&2; exit 1 ;;
esac
echo "== smoke test of dexter_drake $("$venv/bin/python" -I -c 'import dexter_drake as d; print(d.__version__)') at $installed"
echo "   as $who, in $work"

# run NAME EXPECTED_TEXT COMMAND...: run in its own folder, show the tail, require exit 0 and the text.
run() {
  local name="$1" expect="$2"; shift 2
  local dir="$work/$name" start=$SECONDS
  mkdir "$dir" && { [ "$unprivileged" = 0 ] || chown 65534:65534 "$dir"; }
  echo "-- $name: $*"
  if ! (cd "$dir" && "${as_user[@]}" "$@") >"$dir.log" 2>&1; then
    tail -n 30 "$dir.log"; echo "smoke.sh: $name failed" >&2; exit 1
  fi
  if ! grep -q -- "$expect" "$dir.log"; then
    tail -n 30 "$dir.log"; echo "smoke.sh: $name did not print '$expect'" >&2; exit 1
  fi
  tail -n 4 "$dir.log" | sed 's/^/   /'
  echo "   ok ($((SECONDS - start)) s)"
}

run hold "Held the posture" "$cli" hold --duration 0.5
run hold_scenario "Held the posture" "$cli" hold --duration 0.5 \
  --scenario "$("$venv/bin/python" -I -c 'from dexter_drake.dexter.paths import SCENARIOS_DIR as d; print(d / "yawed_box.yaml")')"
run diagram "" "$cli" diagram --law "rom <| kc <| pos <| obs" --out diagrams
run read "classified as ROBOT" "$cli" read --candidates ROBOT,DEXTER,AMHERST "$work/label.png"
run table1 "" "$cli" table1
if [ "$inspect" = 1 ]; then
  run inspect "" "$cli" inspect --no-playback --out inspection
else
  run grasp "" "$cli" fig5 --trials 1 --jobs 1 --duration 0.5
fi
echo "== smoke test passed"
