#!/usr/bin/python3
"""convoy security: create and manage the convoy's DDS Security keystore.

The convoy's processes talk over Fast DDS 2.9.1 with its builtin DDS Security
plugins: PKI-DH (authentication), Access-Permissions (access control) and
AES-GCM-GMAC (cryptography).  This tool creates the files those plugins read
and keeps them in the layout the C++ side expects::

    DIR/identity_ca.pem                    identity CA certificate (self-signed)
    DIR/permissions_ca.pem                 permissions CA certificate (self-signed)
    DIR/private/identity_ca.key            0600 (DIR/private is 0700)
    DIR/private/permissions_ca.key         0600
    DIR/governance.xml, governance.p7s     signed by the permissions CA
    DIR/participants/<name>/cert.pem       signed by the identity CA, "CN=<name>,O=convoy"
    DIR/participants/<name>/key.pem        0600
    DIR/participants/<name>/permissions.xml, permissions.p7s
                                           signed by the permissions CA
    DIR/keystore.json                      {"format": 1, "robots": [...], "participants": [...]}

Threat model, briefly
---------------------
* The *identity CA* vouches for WHO a participant is: a participant proves,
  during the PKI-DH handshake, that it holds the key of a certificate the
  identity CA signed for "CN=<name>,O=convoy".
* The *permissions CA* vouches for WHAT that participant may do: it signs the
  governance document (domain-wide protection: unauthenticated participants
  are refused, discovery, liveliness, data and metadata are encrypted) and
  each participant's permissions document (which topics it may publish or
  subscribe, in which partitions; everything else is denied).
* The two CAs have different keys and different subjects, and each signs only
  its own kind of document.  They are kept apart on purpose: Fast DDS 2.9.1 is
  affected by CVE-2023-24010, which lets a permissions document be accepted
  when it is signed by a CA other than the configured permissions CA.  With
  distinct CAs, whoever can obtain an identity (for example a compromised
  robot) still cannot mint itself broader permissions, and the
  `sign-permissions --signer identity-ca` test helper lets the tests show that
  Fast DDS refuses such a document.
* Private keys are written with umask 077 into files created 0600 before any
  key byte is written; the CA keys live in DIR/private (0700).  Anyone who
  reads DIR/private can impersonate or re-authorise every participant, so
  deploy only DIR/*.pem, DIR/governance.p7s and the robot's own
  participants/<name>/ directory to a robot.

How the permissions are expressed
---------------------------------
In DDS Security a <publish>/<subscribe> block without <partitions> only allows
the default (empty) partition.  Fast DDS 2.9.1 also evaluates a topic against
the FIRST <allow_rule> whose blocks name it, and then accepts any partition
named by ANY block of that same rule.  So every distinct partition set gets
its own <allow_rule> (robot partitions apart from the default partition), and
each topic appears in at most one <allow_rule> per direction; otherwise an
agent allowed "convoy/torques in robot_2" plus "convoy/event in the default
partition" inside one rule could also publish torques in the default
partition.

Validity dates in the permissions documents equal the participant
certificate's validity, in UTC, as YYYY-MM-DDTHH:MM:SS.  (Fast DDS 2.9.1
converts them with mktime(), i.e. as local time, so run the convoy with
TZ=UTC or accept a skew of the UTC offset at both ends of the window.)

The tool uses only the Python standard library and the `openssl` command
(OpenSSL 3.0).  It is normally run as `convoy security <subcommand> ...`.
"""

import argparse
import concurrent.futures
import datetime as dt
import json
import os
import re
import secrets
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from typing import Dict, List, NamedTuple, Optional, Sequence, Tuple

PROG = "convoy security"

# --- Policy constants -------------------------------------------------------

MAX_ROBOTS = 1024
DOMAIN_MIN, DOMAIN_MAX = 0, 232
CA_DAYS = 10 * 365
DEFAULT_DAYS = 365
MAX_DAYS = CA_DAYS
DEFAULT_WARN_DAYS = 30
ORGANIZATION = "convoy"
KEYSTORE_FORMAT = 1
DATE_FORMAT = "%Y-%m-%dT%H:%M:%S"  # --not-before/--not-after and permissions XML

TOPIC_POSE = "convoy/pose"  # one robot's, from a pose source (motion capture)
TOPIC_POSE_FRAME = "convoy/pose_frame"  # the plant's, every robot's of one tick
TOPIC_TORQUES = "convoy/torques"
TOPIC_ASSIGNMENT = "convoy/assignment"
TOPIC_STATUS = "convoy/status"
TOPIC_COMMAND = "convoy/command"
TOPIC_EVENT = "convoy/event"
TOPIC_PLANT_STATUS = "convoy/plant_status"
TOPIC_RECORD_SUMMARY = "convoy/record_summary"
TOPIC_DRIVER_STATUS = "convoy/driver_status"
TOPIC_ANSWERS = "convoy/answers"  # the plant's forwarded answers, for the recorder
ALL_TOPICS = (TOPIC_POSE, TOPIC_POSE_FRAME, TOPIC_TORQUES, TOPIC_ASSIGNMENT, TOPIC_STATUS, TOPIC_COMMAND,
              TOPIC_EVENT, TOPIC_PLANT_STATUS, TOPIC_RECORD_SUMMARY, TOPIC_DRIVER_STATUS,
              TOPIC_ANSWERS)
# Topics that are published per robot, in partition robot_<N>.
ROBOT_PARTITIONED_TOPICS = (TOPIC_TORQUES, TOPIC_STATUS, TOPIC_DRIVER_STATUS)

ALL_ROBOT_PARTITIONS = "robot_*"

IDENTITY_CA = "identity_ca"
PERMISSIONS_CA = "permissions_ca"
CA_SUBJECTS = {
    IDENTITY_CA: "/O=convoy/CN=convoy identity CA",
    PERMISSIONS_CA: "/O=convoy/CN=convoy permissions CA",
}
SIGNER_CHOICES = {"identity-ca": IDENTITY_CA, "permissions-ca": PERMISSIONS_CA}

FIXED_PARTICIPANTS = (
    "convoy-launch",
    "convoy-plant",
    "convoy-supervisor",
    "convoy-supervisor-standby",
    "convoy-record",
    "convoy-mocap",
    "convoy-ctl",
    "convoy-view",
    "convoy-discovery-server",
)
ROBOT_ROLES = ("agent", "driver", "mocap")
ROBOT_NAME_RE = re.compile(r"^convoy-(agent|driver|mocap)-([1-9][0-9]*)$")


class Grant(NamedTuple):
    """One publish or subscribe permission.

    partitions None means the default (empty) partition only, which is what a
    block without a <partitions> element allows.
    """

    action: str  # "publish" or "subscribe"
    topics: Tuple[str, ...]
    partitions: Optional[Tuple[str, ...]] = None


def _pub(topics: Sequence[str], partition: Optional[str] = None) -> Grant:
    return Grant("publish", tuple(topics), (partition,) if partition else None)


def _sub(topics: Sequence[str], partition: Optional[str] = None) -> Grant:
    return Grant("subscribe", tuple(topics), (partition,) if partition else None)


def robot_partition(robot: int) -> str:
    return f"robot_{robot}"


def robot_participants(robot: int) -> List[str]:
    return [f"convoy-{role}-{robot}" for role in ROBOT_ROLES]


_SUPERVISOR_GRANTS = (
    _pub([TOPIC_ASSIGNMENT, TOPIC_EVENT]),
    _sub([TOPIC_STATUS], ALL_ROBOT_PARTITIONS),
    _sub([TOPIC_ASSIGNMENT, TOPIC_COMMAND, TOPIC_PLANT_STATUS, TOPIC_EVENT]),
)

FIXED_GRANTS: Dict[str, Tuple[Grant, ...]] = {
    "convoy-launch": (
        _pub([TOPIC_EVENT]),
        _sub([TOPIC_PLANT_STATUS, TOPIC_EVENT]),
    ),
    "convoy-plant": (
        _pub([TOPIC_POSE_FRAME, TOPIC_PLANT_STATUS, TOPIC_EVENT, TOPIC_ANSWERS]),
        _sub([TOPIC_TORQUES], ALL_ROBOT_PARTITIONS),
        _sub([TOPIC_ASSIGNMENT, TOPIC_RECORD_SUMMARY, TOPIC_EVENT]),
    ),
    "convoy-supervisor": _SUPERVISOR_GRANTS,
    "convoy-supervisor-standby": _SUPERVISOR_GRANTS,
    "convoy-record": (
        _pub([TOPIC_RECORD_SUMMARY, TOPIC_EVENT]),
        _sub([TOPIC_STATUS], ALL_ROBOT_PARTITIONS),
        _sub([TOPIC_ANSWERS, TOPIC_ASSIGNMENT, TOPIC_PLANT_STATUS, TOPIC_EVENT]),
    ),
    # The motion-capture bridge (agents/mocap_app): one participant for every robot it tracks.
    # Poses are not partitioned (nor are the plant's frames); it reads its ROS 2 driver's
    # topics (rt/...), which a secured domain admits only from an identity of this keystore.
    "convoy-mocap": (
        _pub([TOPIC_POSE, TOPIC_EVENT]),
        _sub(["rt/*"]),
    ),
    "convoy-ctl": (  # the operator
        _pub([TOPIC_COMMAND]),
        _sub([TOPIC_STATUS], ALL_ROBOT_PARTITIONS),
        _sub([TOPIC_ASSIGNMENT, TOPIC_EVENT]),
    ),
    "convoy-view": (  # read-only operator viewer: reads everything, writes nothing
        _sub(ROBOT_PARTITIONED_TOPICS, ALL_ROBOT_PARTITIONS),
        _sub([t for t in ALL_TOPICS if t not in ROBOT_PARTITIONED_TOPICS]),
    ),
    # The discovery server only relays discovery: it may join the domain, no more.
    "convoy-discovery-server": (),
}


def robot_grants(role: str, robot: int) -> Tuple[Grant, ...]:
    """The grants of robot `robot`'s participant with the given role."""
    own = robot_partition(robot)
    if role == "agent":
        return (
            _pub([TOPIC_TORQUES, TOPIC_STATUS], own),
            _pub([TOPIC_EVENT]),
            _sub([TOPIC_POSE, TOPIC_POSE_FRAME, TOPIC_ASSIGNMENT]),
            # Its motor board, as its driver reports it (safe stop while it is gone).
            _sub([TOPIC_DRIVER_STATUS], own),
        )
    if role == "driver":
        return (
            _sub([TOPIC_TORQUES], own),
            _pub([TOPIC_DRIVER_STATUS], own),
            _pub([TOPIC_EVENT]),
        )
    if role == "mocap":
        return (
            _pub([TOPIC_POSE, TOPIC_EVENT]),
        )
    raise ValueError(f"unknown robot role {role!r}")


def grants_for(name: str) -> Tuple[Grant, ...]:
    if name in FIXED_GRANTS:
        return FIXED_GRANTS[name]
    match = ROBOT_NAME_RE.match(name)
    if not match:
        raise ValueError(f"unknown participant {name!r}")
    return robot_grants(match.group(1), int(match.group(2)))


def subject_of(name: str) -> str:
    """RFC 2253 subject of a participant, as Fast DDS compares it."""
    return f"CN={name},O={ORGANIZATION}"


# --- Errors and output --------------------------------------------------------


class CliError(Exception):
    """A failure reported as `convoy security: <what>: <cause>`."""

    exit_code = 1

    def __init__(self, what: str, cause: str):
        super().__init__(f"{what}: {cause}")
        self.what = what
        self.cause = cause


class UsageError(CliError):
    """Bad input or usage (exit status 2)."""

    exit_code = 2


class Parser(argparse.ArgumentParser):
    """argparse with the convoy error format and exit status 2."""

    def error(self, message):
        self.print_usage(sys.stderr)
        what = self.prog[len(PROG):].strip() or "usage"
        sys.stderr.write(f"{PROG}: {what}: {message}\n")
        sys.exit(2)


# --- Small helpers ------------------------------------------------------------


def utc_now() -> dt.datetime:
    return dt.datetime.now(dt.timezone.utc).replace(microsecond=0)


def parse_utc(text: str) -> dt.datetime:
    """argparse type for --not-before/--not-after (YYYY-MM-DDTHH:MM:SS, UTC)."""
    try:
        return dt.datetime.strptime(text, DATE_FORMAT).replace(tzinfo=dt.timezone.utc)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a UTC time of the form YYYY-MM-DDTHH:MM:SS") from None


def int_in_range(low: int, high: int):
    """argparse type: an integer in low..high (argparse names the option)."""
    def convert(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be between {low} and {high}, got {value}")
        return value
    return convert


def openssl_time(when: dt.datetime) -> str:
    return when.strftime("%Y%m%d%H%M%SZ")


def xml_time(when: dt.datetime) -> str:
    return when.strftime(DATE_FORMAT)


def human_time(when: dt.datetime) -> str:
    return when.strftime("%Y-%m-%d %H:%M:%S UTC")


_MONTHS = {m: i for i, m in enumerate(
    ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"), 1)}


def parse_openssl_date(text: str) -> dt.datetime:
    """Parse openssl's 'Jan  1 00:00:00 2021 GMT' (locale independent)."""
    parts = text.split()
    if len(parts) != 5 or parts[4] != "GMT" or parts[0] not in _MONTHS:
        raise ValueError(f"unexpected date {text!r}")
    hour, minute, second = (int(p) for p in parts[2].split(":"))
    return dt.datetime(int(parts[3]), _MONTHS[parts[0]], int(parts[1]), hour, minute, second,
                       tzinfo=dt.timezone.utc)


# "40D7620ECC7F0000:error:10800075:PKCS7 routines:PKCS7_verify:certificate verify
# error:../crypto/pkcs7/pk7_smime.c:291:Verify error: self-signed certificate"
_OPENSSL_ERROR_RE = re.compile(
    r"^[0-9A-F]+:error:[0-9A-F]+:[^:]*:(?P<func>[^:]*):(?P<reason>.*?):[^:]*\.c:\d+:?(?P<data>.*)$")


def compact_openssl_stderr(stderr: str) -> str:
    """openssl's stderr on one line, without its progress chatter and with
    the error-queue lines reduced to "function: reason (detail)"."""
    kept = []
    for line in (line.strip() for line in stderr.splitlines()):
        if not line or line.startswith("Using configuration from"):
            continue
        match = _OPENSSL_ERROR_RE.match(line)
        if match:
            if match["reason"] == "unregistered scheme":
                continue  # noise that always accompanies "no such file"
            line = f"{match['func']}: {match['reason']}"
            if match["data"].strip():
                line += f" ({match['data'].strip()})"
        if line not in kept:
            kept.append(line)
    return "; ".join(kept)


def openssl(args: Sequence[str], what: str) -> bytes:
    """Run `openssl args...`; return stdout, raise CliError with its stderr on failure."""
    try:
        result = subprocess.run(["openssl", *args], stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, check=False)
    except FileNotFoundError:
        raise CliError(what, "the openssl command is not installed (apt-get install openssl)") from None
    except OSError as err:
        raise CliError(what, f"cannot run openssl: {err.strerror}") from None
    if result.returncode != 0:
        stderr = compact_openssl_stderr(result.stderr.decode("utf-8", "replace"))
        raise CliError(what, f"openssl {args[0]} failed (exit {result.returncode}): "
                             f"{stderr or 'no message'}")
    return result.stdout


def write_file(path: str, data: bytes, mode: int) -> None:
    """Atomically replace `path` with `data`, with permission bits `mode`.

    The temporary file is created 0600 by mkstemp, so secret data is never
    readable by others, not even for a moment; it is chmod-ed to `mode` (if
    different) only after the data is written and synced.
    """
    directory = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(dir=directory, prefix="." + os.path.basename(path) + ".")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def make_dir(path: str, mode: int) -> None:
    os.makedirs(path, exist_ok=True)
    os.chmod(path, mode)


def read_text(path: str) -> str:
    try:
        with open(path, "r", encoding="utf-8") as handle:
            return handle.read()
    except OSError as err:
        raise CliError(path, err.strerror or str(err)) from None


def run_parallel(func, items):
    """Apply func to every item on a thread pool (openssl does the work in
    child processes); return the results in order; re-raise the first error."""
    items = list(items)
    if len(items) <= 1:
        return [func(item) for item in items]
    workers = min(len(items), max(2, os.cpu_count() or 2))
    with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(func, item) for item in items]
        return [future.result() for future in futures]


# --- Keystore paths -----------------------------------------------------------


class Keystore:
    """Paths of one keystore directory."""

    def __init__(self, root: str):
        self.root = root

    def path(self, *parts: str) -> str:
        return os.path.join(self.root, *parts)

    @property
    def private(self) -> str:
        return self.path("private")

    @property
    def participants(self) -> str:
        return self.path("participants")

    @property
    def json(self) -> str:
        return self.path("keystore.json")

    def ca_cert(self, ca: str) -> str:
        return self.path(f"{ca}.pem")

    def ca_key(self, ca: str) -> str:
        return self.path("private", f"{ca}.key")

    def participant(self, name: str, file: str = "") -> str:
        return self.path("participants", name, file) if file else self.path("participants", name)

    def holds_keystore(self) -> bool:
        markers = [self.json, self.ca_cert(IDENTITY_CA), self.ca_cert(PERMISSIONS_CA),
                   self.ca_key(IDENTITY_CA), self.ca_key(PERMISSIONS_CA)]
        return any(os.path.lexists(p) for p in markers)

    def load(self) -> dict:
        """Read keystore.json; UsageError if DIR is not a keystore."""
        if not os.path.isdir(self.root):
            raise UsageError(self.root, "no such keystore directory (create one with "
                                        f"`{PROG} init {self.root} --robots N`)")
        if not os.path.exists(self.json):
            raise UsageError(self.json, "missing, so this is not a convoy keystore (create one "
                                        f"with `{PROG} init {self.root} --robots N`)")
        try:
            with open(self.json, "r", encoding="utf-8") as handle:
                data = json.load(handle)
        except OSError as err:
            raise CliError(self.json, err.strerror or str(err)) from None
        except ValueError as err:
            raise CliError(self.json, f"not valid JSON: {err}") from None
        if not isinstance(data, dict) or data.get("format") != KEYSTORE_FORMAT:
            raise CliError(self.json, f"unsupported keystore format (expected \"format\": "
                                      f"{KEYSTORE_FORMAT})")
        robots = data.get("robots")
        participants = data.get("participants")
        if (not isinstance(robots, list) or not all(isinstance(r, int) for r in robots)
                or not isinstance(participants, list)
                or not all(isinstance(p, str) for p in participants)):
            raise CliError(self.json, "malformed: \"robots\" must be a list of numbers and "
                                      "\"participants\" a list of names")
        return data

    def save(self, robots: Sequence[int], participants: Sequence[str]) -> None:
        data = {"format": KEYSTORE_FORMAT, "robots": sorted(set(robots)),
                "participants": list(participants)}
        write_file(self.json, (json.dumps(data, indent=2) + "\n").encode(), 0o644)

    def require_cas(self) -> None:
        for ca in (IDENTITY_CA, PERMISSIONS_CA):
            for path in (self.ca_cert(ca), self.ca_key(ca)):
                if not os.path.isfile(path):
                    raise CliError(path, "missing; the keystore is incomplete (recreate it with "
                                         f"`{PROG} init {self.root} --robots N --force`)")


# --- OpenSSL configuration ----------------------------------------------------

# A self-contained configuration, so the system openssl.cnf cannot add or
# change extensions.  Both CAs carry digitalSignature besides keyCertSign and
# cRLSign because they sign S/MIME documents directly: OpenSSL's S/MIME
# verification (PKCS7_verify, used by Fast DDS 2.9.1 and by `openssl smime
# -verify`) rejects a signer whose keyUsage lacks it ("unsuitable certificate
# purpose").  The identity CA needs it too, so that a permissions document
# signed by the identity CA is refused for the right reason (wrong CA), not
# for a key usage technicality.
OPENSSL_CONFIG = """\
[ req ]
distinguished_name = req_dn
prompt = no
string_mask = utf8only

[ req_dn ]

[ ca_ext ]
basicConstraints = critical, CA:true
keyUsage = critical, digitalSignature, keyCertSign, cRLSign
subjectKeyIdentifier = hash

[ ca ]
default_ca = convoy_ca

[ convoy_ca ]
database = {workdir}/index.txt
serial = {workdir}/serial
new_certs_dir = {workdir}
default_md = sha256
policy = convoy_policy
unique_subject = no
copy_extensions = none
email_in_dn = no

[ convoy_policy ]
organizationName = supplied
commonName = supplied

[ participant_ext ]
basicConstraints = critical, CA:false
keyUsage = critical, digitalSignature
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid, issuer
"""


class WorkDir:
    """A private temporary directory with an openssl configuration and CA database."""

    def __enter__(self) -> "WorkDir":
        self.path = tempfile.mkdtemp(prefix="convoy-security-")
        self.config = os.path.join(self.path, "openssl.cnf")
        with open(self.config, "w", encoding="ascii") as handle:
            handle.write(OPENSSL_CONFIG.format(workdir=self.path))
        open(os.path.join(self.path, "index.txt"), "w").close()
        # Random positive 127-bit serial numbers, like `openssl req -x509` uses.
        with open(os.path.join(self.path, "serial"), "w", encoding="ascii") as handle:
            handle.write("%032X\n" % (secrets.randbits(126) | (1 << 120)))
        return self

    def __exit__(self, *exc) -> None:
        shutil.rmtree(self.path, ignore_errors=True)


def generate_key(path: str) -> None:
    """Generate a P-256 private key into `path` (0600 from the first byte)."""
    pem = openssl(["genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256"],
                  f"{path}: generating the private key")
    write_file(path, pem, 0o600)


def create_ca(store: Keystore, ca: str) -> None:
    key = store.ca_key(ca)
    generate_key(key)
    with WorkDir() as work:
        pem = openssl(["req", "-config", work.config, "-x509", "-new", "-key", key, "-sha256",
                       "-days", str(CA_DAYS), "-subj", CA_SUBJECTS[ca], "-extensions", "ca_ext"],
                      f"{store.ca_cert(ca)}: creating the self-signed CA certificate")
    write_file(store.ca_cert(ca), pem, 0o644)


def sign_document(store: Keystore, xml_path: str, p7s_path: str, signer: str) -> None:
    """S/MIME-sign xml_path into p7s_path with the given CA (the format Fast DDS reads)."""
    signed = openssl(["smime", "-sign", "-in", xml_path, "-text",
                      "-signer", store.ca_cert(signer), "-inkey", store.ca_key(signer)],
                     f"{p7s_path}: signing {os.path.basename(xml_path)}")
    write_file(p7s_path, signed, 0o644)


# --- XML documents ------------------------------------------------------------

XSI = "http://www.w3.org/2001/XMLSchema-instance"
GOVERNANCE_XSD = "http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd"
PERMISSIONS_XSD = "http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd"


def _domains_xml(indent: str) -> List[str]:
    return [f"{indent}<domains>",
            f"{indent}  <id_range>",
            f"{indent}    <min>{DOMAIN_MIN}</min>",
            f"{indent}    <max>{DOMAIN_MAX}</max>",
            f"{indent}  </id_range>",
            f"{indent}</domains>"]


def governance_xml() -> str:
    """The governance document.  Element order follows the OMG DDS-Security 1.1
    governance XSD exactly (Fast DDS's parser requires it).  Nothing but
    whitespace may follow </domain_access_rules>: Fast DDS rejects any
    sibling node there, comments included."""
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<!-- convoy DDS Security governance; generated by `convoy security init`. -->",
        f'<dds xmlns:xsi="{XSI}"',
        f'     xsi:noNamespaceSchemaLocation="{GOVERNANCE_XSD}">',
        "  <domain_access_rules>",
        "    <domain_rule>",
        *_domains_xml("      "),
        "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>",
        "      <enable_join_access_control>true</enable_join_access_control>",
        "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>",
        "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>",
        "      <!-- Whole RTPS messages are not additionally protected: data and",
        "           metadata are protected per topic by the topic_rule below. -->",
        "      <rtps_protection_kind>NONE</rtps_protection_kind>",
        "      <topic_access_rules>",
        "        <topic_rule>",
        "          <topic_expression>*</topic_expression>",
        "          <enable_discovery_protection>true</enable_discovery_protection>",
        "          <enable_liveliness_protection>true</enable_liveliness_protection>",
        "          <enable_read_access_control>true</enable_read_access_control>",
        "          <enable_write_access_control>true</enable_write_access_control>",
        "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>",
        "          <data_protection_kind>ENCRYPT</data_protection_kind>",
        "        </topic_rule>",
        "      </topic_access_rules>",
        "    </domain_rule>",
        "  </domain_access_rules>",
        "</dds>",
    ]
    return "\n".join(lines) + "\n"


def allow_rules(grants: Sequence[Grant]) -> List[Tuple[Optional[Tuple[str, ...]], List[Grant]]]:
    """Group grants into <allow_rule>s, one per distinct partition set.

    Fast DDS 2.9.1 picks the first <allow_rule> naming a topic and then accepts
    any partition listed anywhere in that rule's blocks of the same direction,
    so mixing partition sets in one rule would widen them; and a topic named in
    two rules of the same direction would only ever be checked against the
    first.  Partition-scoped rules come first, the default-partition rule last.
    """
    seen: Dict[Tuple[str, str], Optional[Tuple[str, ...]]] = {}
    for grant in grants:
        for topic in grant.topics:
            key = (grant.action, topic)
            if key in seen:
                raise ValueError(f"{grant.action} {topic} granted twice")
            seen[key] = grant.partitions
    groups: Dict[Optional[Tuple[str, ...]], List[Grant]] = {}
    for grant in grants:
        groups.setdefault(grant.partitions, []).append(grant)
    ordered = sorted(groups.items(), key=lambda item: item[0] is None)
    for _, members in ordered:  # publish blocks before subscribe blocks
        members.sort(key=lambda g: g.action != "publish")
    return ordered


def permissions_xml(name: str, not_before: dt.datetime, not_after: dt.datetime) -> str:
    """The permissions document of participant `name` (OMG DDS-Security 1.1
    permissions XSD: grant = subject_name, validity, allow_rule+, default)."""
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f"<!-- Permissions of {name}; generated by `convoy security`. Anything not",
        "     allowed here is denied. A block without <partitions> only allows the",
        "     default (empty) partition. -->",
        f'<dds xmlns:xsi="{XSI}"',
        f'     xsi:noNamespaceSchemaLocation="{PERMISSIONS_XSD}">',
        "  <permissions>",
        f'    <grant name="{name}">',
        f"      <subject_name>{subject_of(name)}</subject_name>",
        "      <validity>",
        f"        <not_before>{xml_time(not_before)}</not_before>",
        f"        <not_after>{xml_time(not_after)}</not_after>",
        "      </validity>",
    ]
    rules = allow_rules(grants_for(name))
    if not rules:
        rules = [(None, [])]  # join the domain only (the discovery server)
    for partitions, members in rules:
        lines.append("      <allow_rule>")
        lines.extend(_domains_xml("        "))
        for grant in members:
            lines.append(f"        <{grant.action}>")
            lines.append("          <topics>")
            lines.extend(f"            <topic>{topic}</topic>" for topic in grant.topics)
            lines.append("          </topics>")
            if partitions is not None:
                lines.append("          <partitions>")
                lines.extend(f"            <partition>{p}</partition>" for p in partitions)
                lines.append("          </partitions>")
            lines.append(f"        </{grant.action}>")
        lines.append("      </allow_rule>")
    lines += [
        "      <default>DENY</default>",
        "    </grant>",
        "  </permissions>",
        "</dds>",
    ]
    return "\n".join(lines) + "\n"


# --- Creating participants ----------------------------------------------------


class Validity(NamedTuple):
    not_before: dt.datetime
    not_after: dt.datetime


def create_participant(store: Keystore, name: str, validity: Validity) -> None:
    """Key, certificate (identity CA) and signed permissions (permissions CA)."""
    directory = store.participant(name)
    make_dir(directory, 0o700)  # holds a private key
    key = store.participant(name, "key.pem")
    cert = store.participant(name, "cert.pem")
    generate_key(key)
    with WorkDir() as work:
        csr = os.path.join(work.path, "request.pem")
        signed = os.path.join(work.path, "cert.pem")
        # /O=.../CN=... in this order prints as "CN=<name>,O=convoy" in RFC 2253.
        openssl(["req", "-config", work.config, "-new", "-key", key, "-sha256",
                 "-subj", f"/O={ORGANIZATION}/CN={name}", "-out", csr],
                f"{cert}: creating the certificate request")
        # `openssl ca` rather than `x509 -req`: OpenSSL 3.0's x509 cannot set
        # an explicit (e.g. past) start date, which the tests need.
        openssl(["ca", "-config", work.config, "-batch", "-notext", "-preserveDN",
                 "-cert", store.ca_cert(IDENTITY_CA), "-keyfile", store.ca_key(IDENTITY_CA),
                 "-extensions", "participant_ext",
                 "-startdate", openssl_time(validity.not_before),
                 "-enddate", openssl_time(validity.not_after),
                 "-in", csr, "-out", signed],
                f"{cert}: signing the certificate with the identity CA")
        with open(signed, "rb") as handle:
            write_file(cert, handle.read(), 0o644)
    xml_path = store.participant(name, "permissions.xml")
    write_file(xml_path, permissions_xml(name, *validity).encode(), 0o644)
    sign_document(store, xml_path, store.participant(name, "permissions.p7s"), PERMISSIONS_CA)


def validity_from(args, now: dt.datetime) -> Validity:
    not_before = args.not_before or now
    not_after = args.not_after or (not_before + dt.timedelta(days=args.days))
    if not_after <= not_before:
        raise UsageError("--not-after", f"{xml_time(not_after)} is not after the start "
                                        f"{xml_time(not_before)}")
    return Validity(not_before, not_after)


# --- Subcommands --------------------------------------------------------------


def cmd_init(args) -> int:
    store = Keystore(args.dir)
    if os.path.lexists(store.root) and not os.path.isdir(store.root):
        raise UsageError(store.root, "exists and is not a directory")
    if store.holds_keystore() and not args.force:
        raise UsageError(store.root, "already holds a keystore (--force overwrites it, "
                                     "re-issuing every CA, key and certificate)")
    validity = validity_from(args, utc_now())
    robots = list(range(1, args.robots + 1))
    names = list(FIXED_PARTICIPANTS) + [n for r in robots for n in robot_participants(r)]

    try:
        if args.force:
            # keystore.json goes first: a half-rebuilt store must not look complete.
            for path in (store.json, store.path("governance.xml"), store.path("governance.p7s")):
                if os.path.lexists(path):
                    os.unlink(path)
            if os.path.isdir(store.participants):
                shutil.rmtree(store.participants)
        created_root = not os.path.isdir(store.root)
        os.makedirs(store.root, exist_ok=True)
        if created_root:
            os.chmod(store.root, 0o755)
        make_dir(store.private, 0o700)  # before any key is written
        make_dir(store.participants, 0o755)

        run_parallel(lambda ca: create_ca(store, ca), (IDENTITY_CA, PERMISSIONS_CA))
        governance = store.path("governance.xml")
        write_file(governance, governance_xml().encode(), 0o644)
        sign_document(store, governance, store.path("governance.p7s"), PERMISSIONS_CA)
        run_parallel(lambda name: create_participant(store, name, validity), names)
        store.save(robots, names)
    except OSError as err:
        raise CliError(err.filename or store.root, err.strerror or str(err)) from None
    except CliError as err:
        raise CliError(err.what, f"{err.cause} (the keystore in {store.root} is incomplete; "
                                 "rerun with --force)") from None

    print(f"keystore {store.root}: 2 CAs, {len(names)} participants, certificates valid "
          f"until {human_time(validity.not_after)}")
    return 0


def cmd_add_robot(args) -> int:
    store = Keystore(args.dir)
    data = store.load()
    store.require_cas()
    robot = args.id
    names = robot_participants(robot)
    existing = [n for n in names if n in data["participants"] or os.path.lexists(store.participant(n))]
    if (robot in data["robots"] or existing) and not args.force:
        raise UsageError(f"robot {robot}", f"already in the keystore {store.root} "
                                           "(--force re-issues its keys and certificates)")
    validity = validity_from(args, utc_now())
    try:
        run_parallel(lambda name: create_participant(store, name, validity), names)
        participants = list(data["participants"]) + [n for n in names if n not in data["participants"]]
        store.save(list(data["robots"]) + [robot], participants)
    except OSError as err:
        raise CliError(err.filename or store.root, err.strerror or str(err)) from None
    print(f"keystore {store.root}: robot {robot} added ({', '.join(names)}), certificates "
          f"valid until {human_time(validity.not_after)}")
    return 0


def cmd_sign_permissions(args) -> int:
    store = Keystore(args.dir)
    data = store.load()
    store.require_cas()
    if args.name not in data["participants"]:
        raise UsageError(args.name, f"no such participant in {store.json}")
    xml_path = store.participant(args.name, "permissions.xml")
    if not os.path.isfile(xml_path):
        raise CliError(xml_path, "missing")
    signer = SIGNER_CHOICES[args.signer]
    p7s = store.participant(args.name, "permissions.p7s")
    sign_document(store, xml_path, p7s, signer)
    note = "" if signer == PERMISSIONS_CA else (
        " (FOR TESTS: Fast DDS must refuse permissions not signed by the permissions CA)")
    print(f"{p7s}: signed by the {args.signer}{note}")
    return 0


class CertInfo(NamedTuple):
    subject: str
    not_before: dt.datetime
    not_after: dt.datetime
    public_key: str


def cert_info(path: str) -> CertInfo:
    out = openssl(["x509", "-in", path, "-noout", "-subject", "-nameopt", "RFC2253",
                   "-startdate", "-enddate", "-pubkey"], f"{path}: reading the certificate")
    text = out.decode("utf-8", "replace")
    fields = {}
    for line in text.splitlines():
        key, sep, value = line.partition("=")
        if sep and key in ("subject", "notBefore", "notAfter"):
            fields[key] = value.strip()
    try:
        return CertInfo(fields["subject"], parse_openssl_date(fields["notBefore"]),
                        parse_openssl_date(fields["notAfter"]),
                        text[text.index("-----BEGIN PUBLIC KEY-----"):].strip())
    except (KeyError, ValueError) as err:
        raise CliError(path, f"cannot understand openssl's description of it: {err}") from None


def verify_cert(cert: str, ca_cert: str) -> Optional[str]:
    """None if `cert` chains to `ca_cert` (times are checked separately), else why not."""
    try:
        openssl(["verify", "-no_check_time", "-CAfile", ca_cert, cert], cert)
    except CliError as err:
        return f"does not verify against {os.path.basename(ca_cert)}: {err.cause}"
    return None


def verify_signed(p7s: str, ca_cert: str) -> Tuple[Optional[str], bytes]:
    """(None, content) if `p7s` is signed by `ca_cert`, else (why not, b"")."""
    if not os.path.isfile(p7s):
        return "missing", b""
    try:
        content = openssl(["smime", "-verify", "-CAfile", ca_cert, "-in", p7s, "-text"], p7s)
    except CliError as err:
        return f"signature does not verify against {os.path.basename(ca_cert)}: {err.cause}", b""
    return None, content


def _one_line(text: str, limit: int = 400) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def check_participant(store: Keystore, name: str, info: CertInfo) -> List[str]:
    """Problems of one participant beyond dates: chain, key, permissions."""
    problems = []
    cert = store.participant(name, "cert.pem")
    why = verify_cert(cert, store.ca_cert(IDENTITY_CA))
    if why:
        problems.append(f"cert.pem {why}")
    key = store.participant(name, "key.pem")
    if not os.path.isfile(key):
        problems.append("key.pem missing")
    else:
        try:
            public = openssl(["pkey", "-in", key, "-pubout"], key).decode().strip()
            if public != info.public_key:
                problems.append("key.pem does not match cert.pem")
        except CliError as err:
            problems.append(f"key.pem unreadable: {err.cause}")
    p7s = store.participant(name, "permissions.p7s")
    why, content = verify_signed(p7s, store.ca_cert(PERMISSIONS_CA))
    if why:
        problems.append(f"permissions.p7s {why}")
    else:
        xml_path = store.participant(name, "permissions.xml")
        normalized = content.replace(b"\r\n", b"\n").decode("utf-8", "replace")
        if os.path.isfile(xml_path) and normalized.strip() != read_text(xml_path).strip():
            problems.append("permissions.p7s does not contain permissions.xml (re-sign it)")
        try:
            subject = ET.fromstring(normalized.encode()).findtext("./permissions/grant/subject_name")
        except ET.ParseError as err:
            subject = None
            problems.append(f"permissions.p7s holds malformed XML: {err}")
        if subject is not None and subject != subject_of(name):
            problems.append(f"permissions grant is for {subject!r}, not {subject_of(name)!r}")
    return [_one_line(p) for p in problems]


def cmd_status(args) -> int:
    store = Keystore(args.dir)
    data = store.load()
    now = utc_now()
    entries: List[Tuple[str, str]] = [(ca, store.ca_cert(ca)) for ca in (IDENTITY_CA, PERMISSIONS_CA)]
    entries += [(name, store.participant(name, "cert.pem")) for name in data["participants"]]

    def examine(entry):
        name, cert = entry
        if not os.path.isfile(cert):
            return name, None, [f"{cert} missing"]
        try:
            info = cert_info(cert)
        except CliError as err:
            return name, None, [_one_line(err.cause)]
        if name in (IDENTITY_CA, PERMISSIONS_CA):
            why = verify_cert(cert, cert)
            problems = [_one_line(f"not a valid self-signed CA: {why}")] if why else []
        else:
            problems = check_participant(store, name, info)
        return name, info, problems

    results = run_parallel(examine, entries)
    governance_problem, _ = verify_signed(store.path("governance.p7s"), store.ca_cert(PERMISSIONS_CA))

    width = max(len(name) for name, _ in entries)
    bad = 0
    soon = 0
    for name, info, problems in results:
        marks = []
        if info is None:
            line = f"{name:<{width}}  (no readable certificate)"
        else:
            seconds_left = (info.not_after - now).total_seconds()
            days_left = int(seconds_left // 86400)
            if seconds_left <= 0:
                marks.append("EXPIRED")
                left = f"expired {int(-seconds_left // 86400)} days ago"
            else:
                left = f"{days_left} days left"
                if days_left < args.warn_days:
                    marks.append("expires soon")
                    soon += 1
            if info.not_before > now:
                marks.append("NOT YET VALID")
            line = (f"{name:<{width}}  {info.subject}  not after {human_time(info.not_after)}"
                    f"  {left}")
        marks += problems
        if info is None or problems or "EXPIRED" in marks or "NOT YET VALID" in marks:
            bad += 1
        print(line + ("  " + "; ".join(marks) if marks else "  ok"))

    if governance_problem:
        bad += 1
    print(f"{'governance':<{width}}  governance.p7s  "
          + (_one_line(governance_problem) if governance_problem else "signed by the permissions CA  ok"))

    total = len(entries)
    if bad:
        print(f"keystore {store.root}: {bad} of {total + 1} entries have problems")
        return 1
    print(f"keystore {store.root}: {total} certificates valid"
          + (f", {soon} expire within {args.warn_days} days" if soon else ""))
    return 0


# --- Command line ---------------------------------------------------------------


def add_validity_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--days", type=int_in_range(1, MAX_DAYS), default=DEFAULT_DAYS,
                        help=f"participant certificate validity in days (default {DEFAULT_DAYS}, "
                             f"at most {MAX_DAYS}; the CAs are valid {CA_DAYS} days)")
    group = parser.add_argument_group(
        "test support", "For tests only: give the participant certificates (and their "
        "permissions) explicit validity times, e.g. to make an already expired certificate.")
    group.add_argument("--not-before", type=parse_utc, metavar="YYYY-MM-DDTHH:MM:SS",
                       help="(for tests) start of validity, UTC (default: now)")
    group.add_argument("--not-after", type=parse_utc, metavar="YYYY-MM-DDTHH:MM:SS",
                       help="(for tests) end of validity, UTC (default: start + --days)")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog=PROG,
        description="Create and manage the convoy's DDS Security keystore (Fast DDS builtin "
                    "PKI-DH, Access-Permissions and AES-GCM-GMAC plugins).",
        epilog="Layout: DIR/{identity_ca,permissions_ca}.pem, DIR/private/*.key, "
               "DIR/governance.{xml,p7s}, DIR/participants/<name>/{cert,key}.pem and "
               "permissions.{xml,p7s}, DIR/keystore.json.")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)

    init = sub.add_parser(
        "init", help="create a new keystore",
        description="Create the identity and permissions CAs, the signed governance, and a "
                    "key, certificate and signed permissions for every fixed participant and "
                    "for the agent, driver and mocap of robots 1..N.")
    init.add_argument("dir", metavar="DIR", help="keystore directory (created if missing)")
    init.add_argument("--robots", type=int_in_range(1, MAX_ROBOTS), required=True,
                      metavar="N", help=f"number of robots, 1..{MAX_ROBOTS}")
    init.add_argument("--force", action="store_true",
                      help="overwrite an existing keystore in DIR (re-issues everything)")
    add_validity_options(init)
    init.set_defaults(func=cmd_init)

    add = sub.add_parser(
        "add-robot", help="add one robot's participants",
        description="Add convoy-agent-ID, convoy-driver-ID and convoy-mocap-ID to an existing "
                    "keystore and record the robot in keystore.json.")
    add.add_argument("dir", metavar="DIR", help="keystore directory")
    add.add_argument("id", metavar="ID", type=int_in_range(1, MAX_ROBOTS),
                     help=f"robot id, 1..{MAX_ROBOTS}")
    add.add_argument("--force", action="store_true",
                     help="re-issue the keys and certificates of a robot already in the keystore")
    add_validity_options(add)
    add.set_defaults(func=cmd_add_robot)

    status = sub.add_parser(
        "status", help="check every certificate and signature",
        description="Print one line per certificate (CAs and participants) with its subject, "
                    "expiry and days left, and check that each certificate chains to the "
                    "identity CA, matches its key, and that each permissions.p7s and "
                    "governance.p7s verifies against the permissions CA.  Exit status 0 if "
                    "everything is valid and nothing has expired, 1 otherwise.")
    status.add_argument("dir", metavar="DIR", help="keystore directory")
    status.add_argument("--warn-days", type=int_in_range(0, 100000),
                        default=DEFAULT_WARN_DAYS, metavar="W",
                        help=f"mark certificates expiring within W days (default {DEFAULT_WARN_DAYS})")
    status.set_defaults(func=cmd_status)

    sign = sub.add_parser(
        "sign-permissions", help="(for tests) re-sign a participant's permissions",
        description="For tests: re-sign participants/NAME/permissions.xml into "
                    "permissions.p7s with the given CA.  Signing with identity-ca produces a "
                    "document Fast DDS must refuse (CVE-2023-24010 regression test).")
    sign.add_argument("dir", metavar="DIR", help="keystore directory")
    sign.add_argument("name", metavar="NAME", help="participant name, e.g. convoy-agent-1")
    sign.add_argument("--signer", required=True, choices=sorted(SIGNER_CHOICES),
                      help="the CA that signs")
    sign.set_defaults(func=cmd_sign_permissions)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    os.umask(0o077)  # nothing this tool creates is readable by others unless chmod-ed
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except CliError as err:
        sys.stderr.write(f"{PROG}: {err.what}: {err.cause}\n")
        return err.exit_code
    except OSError as err:
        sys.stderr.write(f"{PROG}: {err.filename or args.command}: {err.strerror or err}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG}: {args.command}: interrupted\n")
        return 130
    except Exception as err:  # never a traceback
        sys.stderr.write(f"{PROG}: {args.command}: internal error: {type(err).__name__}: {err}\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
