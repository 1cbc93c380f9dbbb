#!/usr/bin/env bash
# The Debian package end to end, on the real system (CI: root on a throwaway machine): builds it
# (cpack -G DEB), lintian reports no error, `apt-get install ./convoy_*.deb` creates the convoy
# user and puts the files in place, the installed `convoy sim` runs paper-sim, an installed
# convoy-agent starts with the installed robot config and stops cleanly on SIGTERM, and
# every unit's ExecStart line runs as the service manager would (run_units.py: a base station and
# robot 1 configured on loopback; each process ready once matched, then STOPPING and exit 0 on
# SIGTERM), `apt-get remove` leaves only the conffiles, and `apt-get purge` removes them and the
# user. Cleans up on every path.
# Runs only with CI=true or CONVOY_PACKAGE_TEST=1 (else skipped: exit 77), as root.
# Usage: deb_test.sh BUILD_DIR
set -euo pipefail
build=$1
if [[ ${CI:-} != true && ${CONVOY_PACKAGE_TEST:-} != 1 ]]; then
  echo "SKIPPED: installs a package into this system; set CONVOY_PACKAGE_TEST=1 (or CI=true) to run"
  exit 77
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "SKIPPED: apt-get install and purge need root"
  exit 77
fi
for tool in cpack lintian apt-get dpkg-query; do
  command -v $tool >/dev/null || { echo "FAIL: $tool not found (deploy/packages.txt)" >&2; exit 1; }
done
if dpkg-query -W -f='${Status}' convoy 2>/dev/null | grep -q installed; then
  echo "FAIL: a convoy package is already installed; this test would replace it" >&2
  exit 1
fi
if getent passwd convoy >/dev/null; then
  echo "FAIL: a convoy user exists already; the test checks that the package creates it" >&2
  exit 1
fi

scratch=$(mktemp -d)
chmod 755 "$scratch"  # the convoy user writes the agent's log there
agent_pid=""
installed=false
cleanup() {
  local status=$?
  [[ -n $agent_pid ]] && kill -KILL "$agent_pid" 2>/dev/null || true
  if $installed; then
    rm -f /etc/convoy/robot-1.pbtxt
    DEBIAN_FRONTEND=noninteractive apt-get purge -y -q convoy >/dev/null 2>&1 || true
    rmdir /etc/convoy 2>/dev/null || true
  fi
  rm -rf "$scratch"
  exit $status
}
trap cleanup EXIT
trap 'exit 130' INT TERM

step() {  # runs a step, shows its output only when it fails
  local what=$1
  shift
  if ! "$@" >"$scratch/step.log" 2>&1; then
    echo "FAIL: $what: $*" >&2
    tail -40 "$scratch/step.log" >&2
    exit 1
  fi
}

step "cpack -G DEB" cpack -G DEB --config "$build/CPackConfig.cmake" -B "$scratch/pkg"
debs=("$scratch"/pkg/convoy_*.deb)
[[ -f ${debs[0]} ]] || { echo "FAIL: cpack made no convoy_*.deb" >&2; ls "$scratch/pkg" >&2; exit 1; }
deb=${debs[0]}
echo "package: $(basename "$deb"), $(du -h "$deb" | cut -f1)"
echo "Depends: $(dpkg-deb -f "$deb" Depends)"
dpkg-deb -f "$deb" Depends | grep -q 'libfastrtps' ||
  { echo "FAIL: Depends has no libfastrtps (dpkg-shlibdeps did not run?)" >&2; exit 1; }
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles >"$scratch/conffiles"
grep -qx /etc/convoy/robot.pbtxt "$scratch/conffiles" ||
  { echo "FAIL: /etc/convoy/robot.pbtxt is not a conffile: $(cat "$scratch/conffiles")" >&2; exit 1; }

lintian --no-tag-display-limit "$deb" >"$scratch/lintian.log" 2>&1 || true
errors=$(grep -c '^E:' "$scratch/lintian.log" || true)
warnings=$(grep -c '^W:' "$scratch/lintian.log" || true)
echo "lintian: $errors errors, $warnings warnings"
if [[ $errors -ne 0 ]]; then
  echo "FAIL: lintian errors:" >&2
  grep '^E:' "$scratch/lintian.log" >&2
  exit 1
fi

installed=true
step "apt-get install" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$deb"
getent passwd convoy >/dev/null || { echo "FAIL: the package made no convoy user" >&2; exit 1; }
shell=$(getent passwd convoy | cut -d: -f7)
[[ $shell == */nologin || $shell == /bin/false ]] ||
  { echo "FAIL: the convoy user has a login shell: $shell" >&2; exit 1; }
for f in /usr/bin/convoy /usr/bin/convoy-agent /usr/bin/convoy-driver /usr/bin/convoy-supervisor \
         /etc/convoy/robot.pbtxt /usr/share/convoy/scenarios/paper-sim.pbtxt \
         /usr/share/convoy/dds/convoy_profiles.xml /lib/systemd/system/convoy-agent@.service \
         /usr/lib/cmake/convoy/convoyConfig.cmake /usr/share/doc/convoy/copyright; do
  [[ -e $f ]] || { echo "FAIL: installed package has no $f" >&2; exit 1; }
done

cd "$scratch"
if ! /usr/bin/convoy sim /usr/share/convoy/scenarios/paper-sim.pbtxt --out "$scratch/sim" \
       --quiet >"$scratch/sim.log" 2>&1; then
  echo "FAIL: installed convoy sim paper-sim exited $?:" >&2
  tail -20 "$scratch/sim.log" >&2
  exit 1
fi
python3 - "$scratch/sim/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
ticks = s["ticks"]
followers = [r for r in s["per_robot"] if r.get("rms_e_d_last10s_m") is not None]
assert s["scenario"] == "paper-sim" and ticks >= 6000, (s["scenario"], ticks)
assert followers and all(r["rms_e_d_last10s_m"] < 0.01 for r in followers), followers
print(f"sim: paper-sim, {ticks} ticks, follower rms e_d (last 10 s) "
      f"{followers[0]['rms_e_d_last10s_m']:.2e} m")
PY

# The installed `convoy report` and `convoy security`, with the source and build tree this
# package was built from hidden (an empty tmpfs over it, in a mount namespace of their own), so
# that they can only run their scripts from /usr/share/convoy.
source_dir=$(cd "$(dirname "$0")/../.." && pwd)
hidden() {
  unshare --mount -- sh -c 'mount -t tmpfs none "$0" && exec "$@"' "$source_dir" "$@"
}
if ! hidden /usr/bin/convoy report "$scratch/sim" --out "$scratch/report" >"$scratch/report.log" 2>&1 ||
   [[ ! -s $scratch/report/report.md ]]; then
  echo "FAIL: the installed convoy report (source tree hidden):" >&2
  tail -20 "$scratch/report.log" >&2
  exit 1
fi
echo "report: $(ls "$scratch/report" | wc -l) files from the installed convoy report"
if ! hidden /usr/bin/convoy security init "$scratch/keystore" --robots 2 >"$scratch/security.log" 2>&1 ||
   [[ ! -f $scratch/keystore/participants/convoy-agent-1/cert.pem ]]; then
  echo "FAIL: the installed convoy security (source tree hidden):" >&2
  tail -20 "$scratch/security.log" >&2
  exit 1
fi
echo "security: $(tail -1 "$scratch/security.log")"

# The installed agent, as the convoy user, with the installed robot config, on a domain of its
# own: no plant and no supervisor, so it waits for an assignment until SIGTERM (setpriv execs
# the agent itself, so $! is its pid and SIGTERM reaches it).
domain=$((150 + $$ % 80))
# Loopback only: the shipped robot file names a base station at 192.168.1.10.
port=$((20000 + $$ % 20000))
server="127.0.0.1:$port"
setpriv --reuid=convoy --regid=convoy --clear-groups -- /usr/bin/convoy-agent \
  --robot /etc/convoy/robot.pbtxt --profiles-file /usr/share/convoy/dds/convoy_profiles.xml \
  --domain $domain --discovery-server "$server" >"$scratch/agent.log" 2>&1 &
agent_pid=$!
for _ in $(seq 100); do
  grep -q 'waiting for an assignment' "$scratch/agent.log" && break
  kill -0 $agent_pid 2>/dev/null || break
  sleep 0.2
done
if ! grep -q 'waiting for an assignment' "$scratch/agent.log"; then
  echo "FAIL: the installed agent did not start:" >&2
  tail -20 "$scratch/agent.log" >&2
  exit 1
fi
sleep 2
kill -0 $agent_pid 2>/dev/null || { echo "FAIL: the agent died while waiting:" >&2; tail -20 "$scratch/agent.log" >&2; exit 1; }
kill -TERM $agent_pid
code=0
wait $agent_pid || code=$?
agent_pid=""
if [[ $code -ne 0 ]] || ! grep -q 'stopping' "$scratch/agent.log"; then
  echo "FAIL: the agent's exit after SIGTERM: status $code" >&2
  tail -20 "$scratch/agent.log" >&2
  exit 1
fi
echo "agent: $(grep -m1 'waiting for an assignment' "$scratch/agent.log" | sed 's/.*agent 1: //' | cut -c1-120)..."
grep -q 'profiles file /usr/share/convoy/dds/convoy_profiles.xml' "$scratch/agent.log" ||
  { echo "FAIL: the agent did not load the installed DDS profiles" >&2; exit 1; }
echo "agent: exit 0 after SIGTERM"

# A base station and robot 1 on this machine, configured as README's "Installing the package
# and the services" says, but on loopback and the test's own domain: the discovery server on
# 127.0.0.1, every robot file and the supervisor's scenario pointing at it.
loopback() {  # FILE: its dds block on the test's domain and discovery server
  sed -i -e "s/domain_id: [0-9]*/domain_id: $domain/" \
         -e "s/discovery_server: \"[^\"]*\"/discovery_server: \"$server\"/" "$1"
}
printf 'CONVOY_DISCOVERY_ADDRESS=127.0.0.1\nCONVOY_DISCOVERY_PORT=%s\n' "$port" >/etc/convoy/discovery.env
cp /etc/convoy/robot.pbtxt /etc/convoy/robot-1.pbtxt
loopback /etc/convoy/robot-1.pbtxt
sed -i 's|device: "[^"]*"|device: "/dev/convoy-test-no-such-board"|' /etc/convoy/robot-1.pbtxt
loopback /etc/convoy/mocap.pbtxt
sed -i -e 's/bind_address: "[^"]*"/bind_address: "127.0.0.1"/' \
       -e "s/port: 5005/port: $((port + 1))/" /etc/convoy/mocap.pbtxt
cp /usr/share/convoy/scenarios/paper-sim.pbtxt "$scratch/base.pbtxt"
printf 'dds { domain_id: %s discovery: SERVER discovery_server: "%s" }\n' "$domain" "$server" \
  >>"$scratch/base.pbtxt"
chmod 644 "$scratch/base.pbtxt"
printf 'CONVOY_SCENARIO=%s\n' "$scratch/base.pbtxt" >/etc/convoy/supervisor.env
mkdir -m 755 "$scratch/units"
if ! python3 "$(dirname "$0")/run_units.py" /lib/systemd/system "$scratch/units" \
       convoy-discovery convoy-supervisor convoy-agent@1 convoy-driver@1 convoy-mocap; then
  for log in "$scratch"/units/*.log; do
    echo "--- $(basename "$log") (tail)" >&2
    tail -15 "$log" >&2
  done
  exit 1
fi

step "apt-get remove" env DEBIAN_FRONTEND=noninteractive apt-get remove -y -q convoy
for f in /usr/bin/convoy /usr/bin/convoy-agent /usr/share/convoy /lib/systemd/system/convoy-agent@.service; do
  [[ ! -e $f ]] || { echo "FAIL: $f is still there after remove" >&2; exit 1; }
done
while read -r conffile; do
  [[ -f $conffile ]] || { echo "FAIL: remove took the conffile $conffile" >&2; exit 1; }
done <"$scratch/conffiles"
left=$(find /etc/convoy -type f | sort)
expected=$(sort "$scratch/conffiles"; echo /etc/convoy/robot-1.pbtxt)
[[ $left == "$(sort <<<"$expected")" ]] ||
  { echo "FAIL: after remove /etc/convoy holds $left, expected the conffiles and robot-1.pbtxt" >&2; exit 1; }
echo "remove: binaries, units and shared files gone; $(wc -l <"$scratch/conffiles") conffiles kept"
rm /etc/convoy/robot-1.pbtxt  # the operator's own file, not the package's

step "apt-get purge" env DEBIAN_FRONTEND=noninteractive apt-get purge -y -q convoy
installed=false
for f in /usr/bin/convoy /usr/bin/convoy-agent /etc/convoy /usr/share/convoy \
         /lib/systemd/system/convoy-agent@.service /usr/lib/cmake/convoy /usr/share/doc/convoy; do
  [[ ! -e $f ]] || { echo "FAIL: $f is still there after purge" >&2; exit 1; }
done
if getent passwd convoy >/dev/null || getent group convoy >/dev/null; then
  echo "FAIL: the convoy user or group is still there after purge" >&2
  exit 1
fi
echo "purge: files, user and group gone"
