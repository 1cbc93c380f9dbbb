#!/usr/bin/env bash
# The convoy systemd units: `systemd-analyze verify` is clean (in a scratch root holding the
# system's units, the convoy units and stand-ins for their executables, since verify checks
# that ExecStart= exists), a broken unit is caught (the check bites), and
# `systemd-analyze security --offline=true` rates each unit below 4.0 ("OK").
# Usage: systemd_units_test.sh UNITS_DIR
set -euo pipefail
units_dir=$1
command -v systemd-analyze >/dev/null || {
  echo "FAIL: systemd-analyze not found (Debian package systemd, deploy/packages.txt)" >&2
  exit 1
}
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/usr/bin" "$root/lib/systemd/system" "$root/etc/convoy"
cp -a /lib/systemd/system/. "$root/lib/systemd/system/"
cp "$units_dir"/*.service "$root/lib/systemd/system/"
for exe in convoy convoy-agent convoy-driver convoy-mocap convoy-supervisor; do
  printf '#!/bin/sh\nexit 0\n' >"$root/usr/bin/$exe"
  chmod 755 "$root/usr/bin/$exe"
done
instances=()
for unit in "$units_dir"/*.service; do
  name=$(basename "$unit")
  [[ $name == *@.service ]] && name=${name%@.service}@1.service
  instances+=("$name")
done
[[ ${#instances[@]} -eq 5 ]] || { echo "FAIL: expected 5 units, got ${instances[*]}" >&2; exit 1; }

status=0
if ! out=$(systemd-analyze verify --man=no --root="$root" "${instances[@]}" 2>&1) || [[ -n $out ]]; then
  echo "FAIL: systemd-analyze verify ${instances[*]}:" >&2
  echo "$out" >&2
  status=1
else
  echo "verify: clean (${instances[*]})"
fi

# The check bites: a unit with an unknown Type= and a missing executable fails verify.
sed -e 's/^Type=notify/Type=bogus/' -e 's|/usr/bin/convoy-agent|/usr/bin/convoy-absent|' \
  "$units_dir/convoy-agent@.service" >"$root/lib/systemd/system/convoy-broken@.service"
if systemd-analyze verify --man=no --root="$root" convoy-broken@1.service >/dev/null 2>&1; then
  echo "FAIL: verify accepted a broken unit (Type=bogus, missing executable)" >&2
  status=1
fi

for unit in "$units_dir"/*.service; do
  line=$(systemd-analyze security --offline=true --no-pager "$unit" 2>&1 | grep 'Overall exposure level' || true)
  score=$(sed -nE 's/.*: ([0-9]+\.[0-9]+) .*/\1/p' <<<"$line")
  if [[ -z $score ]]; then
    echo "FAIL: no exposure score for $unit: $(systemd-analyze security --offline=true "$unit" 2>&1 | tail -3)" >&2
    status=1
  elif awk -v s="$score" 'BEGIN { exit !(s < 4.0) }'; then
    echo "security: $(basename "$unit") $score OK"
  else
    echo "FAIL: security: $(basename "$unit") $score, expected < 4.0" >&2
    status=1
  fi
done
exit $status
