#!/usr/bin/python3
"""Property tests of security/convoy_security.py (the `convoy security` keystore tool).

Run with `/usr/bin/python3 -m unittest security/test_convoy_security.py` or
`python3 security/test_convoy_security.py`.  Needs the openssl command.

One keystore (--robots 2) is created once per run; tests that change a
keystore work on a copy of it, so the tests are independent of their order.
"""

import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET
from datetime import datetime, timezone

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "convoy_security.py")

FIXED = ["convoy-launch", "convoy-plant", "convoy-supervisor", "convoy-supervisor-standby",
         "convoy-record", "convoy-mocap", "convoy-ctl", "convoy-view", "convoy-discovery-server"]


def robot_names(robot):
    return [f"convoy-agent-{robot}", f"convoy-driver-{robot}", f"convoy-mocap-{robot}"]


EXPECTED = FIXED + robot_names(1) + robot_names(2)
PARTICIPANT_FILES = ("cert.pem", "key.pem", "permissions.xml", "permissions.p7s")


def run_tool(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, check=False)


def openssl_ok(*args):
    return subprocess.run(["openssl", *args], stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL, check=False).returncode == 0


def openssl_out(*args):
    return subprocess.run(["openssl", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, check=True).stdout


def cert_verifies(cert, ca):
    return openssl_ok("verify", "-CAfile", ca, cert)


def smime_verifies(p7s, ca):
    return openssl_ok("smime", "-verify", "-CAfile", ca, "-in", p7s, "-text", "-out", os.devnull)


def rfc2253_subject(cert):
    out = openssl_out("x509", "-in", cert, "-noout", "-subject", "-nameopt", "RFC2253")
    return out.strip().partition("=")[2]


def cert_dates(cert):
    out = openssl_out("x509", "-in", cert, "-noout", "-startdate", "-enddate")
    fields = dict(line.split("=", 1) for line in out.strip().splitlines())
    parse = lambda text: datetime.strptime(text, "%b %d %H:%M:%S %Y GMT")  # noqa: E731
    return parse(fields["notBefore"]), parse(fields["notAfter"])


def effective_partitions(permissions_xml, action, topic):
    """The partitions in which the grant lets `action` happen on `topic`, evaluated
    the way Fast DDS 2.9.1 does: the FIRST allow_rule with an `action` block naming
    the topic decides, and any partition named by any `action` block of that rule
    is accepted ("" is the default partition, allowed by a block without
    <partitions>).  None if no rule names the topic."""
    root = ET.parse(permissions_xml).getroot()
    for rule in root.iterfind("./permissions/grant/allow_rule"):
        blocks = rule.findall(action)
        if any(t.text == topic for b in blocks for t in b.iterfind("./topics/topic")):
            partitions = set()
            for block in blocks:
                names = [p.text or "" for p in block.iterfind("./partitions/partition")]
                partitions.update(names if block.find("partitions") is not None else [""])
            return partitions
    return None


def named_topics(permissions_xml, action):
    root = ET.parse(permissions_xml).getroot()
    return {t.text for t in root.iterfind(f"./permissions/grant/allow_rule/{action}/topics/topic")}


class KeystoreTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="convoy-security-test-")
        cls.store = os.path.join(cls.tmp, "keystore")
        result = run_tool("init", cls.store, "--robots", "2")
        if result.returncode != 0:
            raise RuntimeError(f"init failed: {result.stderr}")
        cls.init_stdout = result.stdout

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def p(self, *parts):
        return os.path.join(self.store, *parts)

    def participant(self, name, file):
        return self.p("participants", name, file)

    def copy_store(self):
        copy = tempfile.mkdtemp(prefix="copy-", dir=self.tmp)
        os.rmdir(copy)
        shutil.copytree(self.store, copy)
        return copy

    def assertCliError(self, result, code, *needles):
        self.assertEqual(result.returncode, code, result.stderr)
        self.assertNotIn("Traceback", result.stderr)
        self.assertIn("convoy security: ", result.stderr)
        for needle in needles:
            self.assertIn(needle, result.stderr)

    # --- layout -----------------------------------------------------------

    def test_init_summary_line(self):
        self.assertRegex(self.init_stdout.strip(),
                         rf"^keystore {self.store}: 2 CAs, {len(EXPECTED)} participants, "
                         r"certificates valid until \d{4}-\d\d-\d\d")

    def test_every_expected_file_exists(self):
        for rel in ("identity_ca.pem", "permissions_ca.pem", "private/identity_ca.key",
                    "private/permissions_ca.key", "governance.xml", "governance.p7s",
                    "keystore.json"):
            self.assertTrue(os.path.isfile(self.p(rel)), rel)
        for name in EXPECTED:
            for file in PARTICIPANT_FILES:
                self.assertTrue(os.path.isfile(self.participant(name, file)), (name, file))
        self.assertEqual(sorted(os.listdir(self.p("participants"))), sorted(EXPECTED))
        with open(self.p("keystore.json")) as handle:
            data = json.load(handle)
        self.assertEqual(data, {"format": 1, "robots": [1, 2], "participants": EXPECTED})

    def test_keys_are_private(self):
        mode = lambda path: stat.S_IMODE(os.stat(path).st_mode)  # noqa: E731
        self.assertEqual(mode(self.p("private")), 0o700)
        keys = [self.p("private", "identity_ca.key"), self.p("private", "permissions_ca.key")]
        keys += [self.participant(n, "key.pem") for n in EXPECTED]
        for key in keys:
            self.assertEqual(mode(key), 0o600, key)
        # Property over the whole store: whatever holds key material is 0600,
        # and no file (not even a leftover temporary) is group/other writable.
        for directory, _, files in os.walk(self.store):
            for file in files:
                path = os.path.join(directory, file)
                self.assertFalse(mode(path) & 0o022, path)
                with open(path, "rb") as handle:
                    if b"PRIVATE KEY" in handle.read():
                        self.assertEqual(mode(path), 0o600, path)
                        self.assertIn(path, keys)

    # --- certificates -------------------------------------------------------

    def test_cas_are_distinct_self_signed_cas(self):
        identity, permissions = self.p("identity_ca.pem"), self.p("permissions_ca.pem")
        self.assertNotEqual(rfc2253_subject(identity), rfc2253_subject(permissions))
        pubkey = lambda c: openssl_out("x509", "-in", c, "-noout", "-pubkey")  # noqa: E731
        self.assertNotEqual(pubkey(identity), pubkey(permissions))
        for ca in (identity, permissions):
            self.assertTrue(cert_verifies(ca, ca), ca)
            text = openssl_out("x509", "-in", ca, "-noout", "-text")
            self.assertRegex(text, r"Basic Constraints: critical\s+CA:TRUE")
            self.assertRegex(text, r"Key Usage: critical\s+.*Certificate Sign, CRL Sign")
            self.assertIn("ecdsa-with-SHA256", text)
            self.assertIn("prime256v1", text)
        self.assertFalse(cert_verifies(identity, permissions))
        self.assertFalse(cert_verifies(permissions, identity))

    def test_participant_certs_chain_to_the_identity_ca_only(self):
        for name in EXPECTED:
            cert = self.participant(name, "cert.pem")
            self.assertTrue(cert_verifies(cert, self.p("identity_ca.pem")), name)
            self.assertFalse(cert_verifies(cert, self.p("permissions_ca.pem")), name)

    def test_participant_cert_properties(self):
        for name in ("convoy-agent-2", "convoy-view"):
            text = openssl_out("x509", "-in", self.participant(name, "cert.pem"), "-noout", "-text")
            self.assertRegex(text, r"Basic Constraints: critical\s+CA:FALSE")
            self.assertIn("ecdsa-with-SHA256", text)
            self.assertIn("prime256v1", text)
            # The key belongs to the certificate.
            key_pub = openssl_out("pkey", "-in", self.participant(name, "key.pem"), "-pubout")
            cert_pub = openssl_out("x509", "-in", self.participant(name, "cert.pem"),
                                   "-noout", "-pubkey")
            self.assertEqual(key_pub, cert_pub)

    def test_subjects_print_as_rfc2253_cn_o(self):
        for name in EXPECTED:
            self.assertEqual(rfc2253_subject(self.participant(name, "cert.pem")),
                             f"CN={name},O=convoy")

    # --- signed documents ----------------------------------------------------

    def test_permissions_signed_by_the_permissions_ca_only(self):
        for name in EXPECTED:
            p7s = self.participant(name, "permissions.p7s")
            self.assertTrue(smime_verifies(p7s, self.p("permissions_ca.pem")), name)
            self.assertFalse(smime_verifies(p7s, self.p("identity_ca.pem")), name)

    def test_governance_signed_by_the_permissions_ca_only(self):
        self.assertTrue(smime_verifies(self.p("governance.p7s"), self.p("permissions_ca.pem")))
        self.assertFalse(smime_verifies(self.p("governance.p7s"), self.p("identity_ca.pem")))

    def test_governance_content_and_element_order(self):
        root = ET.parse(self.p("governance.xml")).getroot()
        self.assertEqual(root.tag, "dds")
        rules = root.findall("./domain_access_rules/domain_rule")
        self.assertEqual(len(rules), 1)
        rule = rules[0]
        self.assertEqual([c.tag for c in rule], [
            "domains", "allow_unauthenticated_participants", "enable_join_access_control",
            "discovery_protection_kind", "liveliness_protection_kind", "rtps_protection_kind",
            "topic_access_rules"])
        self.assertEqual(rule.findtext("domains/id_range/min"), "0")
        self.assertEqual(rule.findtext("domains/id_range/max"), "232")
        self.assertEqual([rule.findtext(t) for t in (
            "allow_unauthenticated_participants", "enable_join_access_control",
            "discovery_protection_kind", "liveliness_protection_kind", "rtps_protection_kind")],
            ["false", "true", "ENCRYPT", "ENCRYPT", "NONE"])
        topic_rules = rule.findall("topic_access_rules/topic_rule")
        self.assertEqual(len(topic_rules), 1)
        self.assertEqual([(c.tag, c.text) for c in topic_rules[0]], [
            ("topic_expression", "*"), ("enable_discovery_protection", "true"),
            ("enable_liveliness_protection", "true"), ("enable_read_access_control", "true"),
            ("enable_write_access_control", "true"), ("metadata_protection_kind", "ENCRYPT"),
            ("data_protection_kind", "ENCRYPT")])

    # --- permissions -----------------------------------------------------------

    def test_agent2_publishes_torques_only_in_robot_2(self):
        xml_path = self.participant("convoy-agent-2", "permissions.xml")
        self.assertEqual(effective_partitions(xml_path, "publish", "convoy/torques"), {"robot_2"})
        self.assertEqual(effective_partitions(xml_path, "publish", "convoy/status"), {"robot_2"})
        self.assertEqual(effective_partitions(xml_path, "publish", "convoy/event"), {""})
        self.assertEqual(effective_partitions(xml_path, "subscribe", "convoy/pose"), {""})
        self.assertEqual(effective_partitions(xml_path, "subscribe", "convoy/pose_frame"), {""})
        self.assertEqual(effective_partitions(xml_path, "subscribe", "convoy/assignment"), {""})
        self.assertEqual(named_topics(xml_path, "publish"),
                         {"convoy/torques", "convoy/status", "convoy/event"})
        self.assertEqual(effective_partitions(xml_path, "subscribe", "convoy/driver_status"),
                         {"robot_2"})
        self.assertEqual(named_topics(xml_path, "subscribe"),
                         {"convoy/pose", "convoy/pose_frame", "convoy/assignment",
                          "convoy/driver_status"})
        self.assertIsNone(effective_partitions(xml_path, "subscribe", "convoy/torques"))

    def test_permission_table(self):
        def grants(name):
            xml_path = self.participant(name, "permissions.xml")
            return {(action, topic): effective_partitions(xml_path, action, topic)
                    for action in ("publish", "subscribe")
                    for topic in named_topics(xml_path, action)}
        d, r = {""}, {"robot_*"}
        self.assertEqual(grants("convoy-driver-1"), {
            ("subscribe", "convoy/torques"): {"robot_1"},
            ("publish", "convoy/driver_status"): {"robot_1"}, ("publish", "convoy/event"): d})
        self.assertEqual(grants("convoy-mocap-2"), {
            ("publish", "convoy/pose"): d, ("publish", "convoy/event"): d})
        # The one bridge for every tracked robot (convoy-mocap): poses out, its ROS 2 driver's
        # rt/ topics in.
        self.assertEqual(grants("convoy-mocap"), {
            ("publish", "convoy/pose"): d, ("publish", "convoy/event"): d,
            ("subscribe", "rt/*"): d})
        self.assertEqual(grants("convoy-plant"), {
            ("publish", "convoy/pose_frame"): d, ("publish", "convoy/plant_status"): d,
            ("publish", "convoy/event"): d, ("publish", "convoy/answers"): d,
            ("subscribe", "convoy/torques"): r,
            ("subscribe", "convoy/assignment"): d, ("subscribe", "convoy/record_summary"): d,
            ("subscribe", "convoy/event"): d})
        supervisor = {
            ("publish", "convoy/assignment"): d, ("publish", "convoy/event"): d,
            ("subscribe", "convoy/status"): r, ("subscribe", "convoy/assignment"): d,
            ("subscribe", "convoy/command"): d, ("subscribe", "convoy/plant_status"): d,
            ("subscribe", "convoy/event"): d}
        self.assertEqual(grants("convoy-supervisor"), supervisor)
        self.assertEqual(grants("convoy-supervisor-standby"), supervisor)
        self.assertEqual(grants("convoy-record"), {
            ("publish", "convoy/record_summary"): d, ("publish", "convoy/event"): d,
            ("subscribe", "convoy/answers"): d, ("subscribe", "convoy/status"): r,
            ("subscribe", "convoy/assignment"): d, ("subscribe", "convoy/plant_status"): d,
            ("subscribe", "convoy/event"): d})
        self.assertEqual(grants("convoy-launch"), {
            ("publish", "convoy/event"): d, ("subscribe", "convoy/plant_status"): d,
            ("subscribe", "convoy/event"): d})
        self.assertEqual(grants("convoy-ctl"), {
            ("publish", "convoy/command"): d, ("subscribe", "convoy/status"): r,
            ("subscribe", "convoy/assignment"): d, ("subscribe", "convoy/event"): d})
        view = grants("convoy-view")
        self.assertEqual({k for k in view if k[0] == "publish"}, set())
        self.assertEqual(len(view), 11)
        self.assertEqual(view[("subscribe", "convoy/torques")], r)
        self.assertEqual(view[("subscribe", "convoy/status")], r)
        self.assertEqual(view[("subscribe", "convoy/pose")], d)
        self.assertEqual(view[("subscribe", "convoy/pose_frame")], d)
        self.assertEqual(grants("convoy-discovery-server"), {})

    def test_permissions_structure(self):
        for name in EXPECTED:
            xml_path = self.participant(name, "permissions.xml")
            grant_list = ET.parse(xml_path).getroot().findall("./permissions/grant")
            self.assertEqual(len(grant_list), 1, name)
            grant = grant_list[0]
            tags = [c.tag for c in grant]
            self.assertEqual(tags[:2], ["subject_name", "validity"], name)
            self.assertEqual(tags[-1], "default", name)
            self.assertTrue(tags[2:-1] and set(tags[2:-1]) == {"allow_rule"}, name)
            self.assertEqual(grant.findtext("default"), "DENY", name)
            self.assertEqual(grant.findtext("subject_name"), f"CN={name},O=convoy")
            # Validity equals the certificate's.
            not_before, not_after = cert_dates(self.participant(name, "cert.pem"))
            self.assertEqual(grant.findtext("validity/not_before"),
                             not_before.strftime("%Y-%m-%dT%H:%M:%S"))
            self.assertEqual(grant.findtext("validity/not_after"),
                             not_after.strftime("%Y-%m-%dT%H:%M:%S"))
            for rule in grant.iterfind("allow_rule"):
                self.assertEqual(rule[0].tag, "domains")
                self.assertEqual((rule.findtext("domains/id_range/min"),
                                  rule.findtext("domains/id_range/max")), ("0", "232"))
                # One partition set per allow_rule and direction, so that Fast DDS
                # cannot combine a topic of one block with a partition of another.
                for action in ("publish", "subscribe"):
                    sets = {tuple(p.text for p in b.iterfind("partitions/partition"))
                            for b in rule.iterfind(action)}
                    self.assertLessEqual(len(sets), 1, (name, action))
            # Each topic is named by at most one allow_rule per direction.
            for action in ("publish", "subscribe"):
                seen = []
                for rule in grant.iterfind("allow_rule"):
                    seen += sorted({t.text for t in rule.iterfind(f"{action}/topics/topic")})
                self.assertEqual(len(seen), len(set(seen)), (name, action))

    # --- subcommands -----------------------------------------------------------

    def test_add_robot(self):
        store = self.copy_store()
        result = run_tool("add-robot", store, "3")
        self.assertEqual(result.returncode, 0, result.stderr)
        for name in robot_names(3):
            for file in PARTICIPANT_FILES:
                self.assertTrue(os.path.isfile(os.path.join(store, "participants", name, file)))
            cert = os.path.join(store, "participants", name, "cert.pem")
            self.assertTrue(cert_verifies(cert, os.path.join(store, "identity_ca.pem")))
            self.assertEqual(rfc2253_subject(cert), f"CN={name},O=convoy")
        with open(os.path.join(store, "keystore.json")) as handle:
            data = json.load(handle)
        self.assertEqual(data["robots"], [1, 2, 3])
        self.assertEqual(data["participants"], EXPECTED + robot_names(3))
        agent3 = os.path.join(store, "participants", "convoy-agent-3", "permissions.xml")
        self.assertEqual(effective_partitions(agent3, "publish", "convoy/torques"), {"robot_3"})
        # An existing robot is refused without --force.
        self.assertCliError(run_tool("add-robot", store, "3"), 2, "--force")
        self.assertCliError(run_tool("add-robot", store, "1"), 2, "--force")
        self.assertCliError(run_tool("add-robot", store, "0"), 2, "between 1 and 1024")

    def test_add_robot_needs_a_keystore(self):
        empty = tempfile.mkdtemp(dir=self.tmp)
        self.assertCliError(run_tool("add-robot", empty, "3"), 2, "keystore.json")
        self.assertEqual(os.listdir(empty), [])

    def test_status(self):
        result = run_tool("status", self.store)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        for name in ["identity_ca", "permissions_ca"] + EXPECTED:
            self.assertRegex(result.stdout, rf"(?m)^{name} +CN=")
        self.assertNotIn("EXPIRED", result.stdout)

        store = self.copy_store()
        added = run_tool("add-robot", store, "4", "--not-before", "2020-01-01T00:00:00",
                         "--not-after", "2021-01-01T00:00:00")
        self.assertEqual(added.returncode, 0, added.stderr)
        agent4 = os.path.join(store, "participants", "convoy-agent-4")
        self.assertEqual(cert_dates(os.path.join(agent4, "cert.pem")),
                         (datetime(2020, 1, 1), datetime(2021, 1, 1)))
        grant = ET.parse(os.path.join(agent4, "permissions.xml")).getroot().find(
            "./permissions/grant")
        self.assertEqual(grant.findtext("validity/not_before"), "2020-01-01T00:00:00")
        self.assertEqual(grant.findtext("validity/not_after"), "2021-01-01T00:00:00")

        result = run_tool("status", store)
        self.assertEqual(result.returncode, 1, result.stdout)
        lines = {line.split()[0]: line for line in result.stdout.splitlines() if line.strip()}
        self.assertIn("EXPIRED", lines["convoy-agent-4"])
        self.assertNotIn("EXPIRED", lines["convoy-agent-1"])
        # A short warning window flags nothing on the fresh store; a long one flags all.
        self.assertNotIn("expires soon", run_tool("status", self.store).stdout)
        warned = run_tool("status", self.store, "--warn-days", "400")
        self.assertEqual(warned.returncode, 0)
        self.assertIn("expires soon", warned.stdout)

    def test_init_refuses_an_existing_keystore(self):
        with open(self.p("identity_ca.pem"), "rb") as handle:
            before = handle.read()
        self.assertCliError(run_tool("init", self.store, "--robots", "2"), 2, "--force")
        with open(self.p("identity_ca.pem"), "rb") as handle:
            self.assertEqual(handle.read(), before)

    def test_init_rejects_bad_robot_counts(self):
        for count in ("0", "2000", "two"):
            target = os.path.join(self.tmp, f"bad-{count}")
            self.assertCliError(run_tool("init", target, "--robots", count), 2, "--robots")
            self.assertFalse(os.path.exists(target))
        target = os.path.join(self.tmp, "bad")
        self.assertIn("between 1 and 1024", run_tool("init", target, "--robots", "0").stderr)
        self.assertIn("between 1 and 1024", run_tool("init", target, "--robots", "2000").stderr)

    def test_sign_permissions_with_the_identity_ca(self):
        store = self.copy_store()
        result = run_tool("sign-permissions", store, "convoy-agent-1", "--signer", "identity-ca")
        self.assertEqual(result.returncode, 0, result.stderr)
        p7s = os.path.join(store, "participants", "convoy-agent-1", "permissions.p7s")
        self.assertTrue(smime_verifies(p7s, os.path.join(store, "identity_ca.pem")))
        self.assertFalse(smime_verifies(p7s, os.path.join(store, "permissions_ca.pem")))
        status = run_tool("status", store)
        self.assertEqual(status.returncode, 1)
        self.assertRegex(status.stdout, r"(?m)^convoy-agent-1 .*permissions\.p7s")
        # And back: signing with the permissions CA repairs it.
        run_tool("sign-permissions", store, "convoy-agent-1", "--signer", "permissions-ca")
        self.assertEqual(run_tool("status", store).returncode, 0)
        self.assertCliError(run_tool("sign-permissions", store, "convoy-nobody",
                                     "--signer", "identity-ca"), 2, "convoy-nobody")

    def test_help_and_usage_errors(self):
        for sub in ([], ["init"], ["add-robot"], ["status"], ["sign-permissions"]):
            result = run_tool(*sub, "--help")
            self.assertEqual(result.returncode, 0, sub)
            self.assertIn("usage: convoy security", result.stdout)
        self.assertIn("for tests", run_tool("init", "--help").stdout.lower())
        self.assertCliError(run_tool(), 2)
        self.assertCliError(run_tool("frobnicate"), 2)
        self.assertCliError(run_tool("status", os.path.join(self.tmp, "missing")), 2, "missing")
        self.assertCliError(run_tool("init", os.path.join(self.tmp, "n"), "--robots", "1",
                                     "--not-after", "yesterday"), 2, "YYYY-MM-DDTHH:MM:SS")


if __name__ == "__main__":
    unittest.main()
