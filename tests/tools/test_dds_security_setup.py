#!/usr/bin/python3
"""tools/dds_security_setup.sh: one SROS 2-style enclave per participant; the identities (vehicle, ground and
observer verify against the CA; the stranger only against its own; the expired one not at all), each key matching its
certificate; governance and permissions signed so that openssl's S/MIME check (the builtin Access-Permissions
plugin's) passes against the enclave's permissions CA and fails once a byte is changed or against another CA; the
permissions' subjects taken from the certificates with the grants the roles need; the documents' element order as
Fast DDS 2.9 parses it; enrolling a station (a grant of its role under its certificate's subject, the documents signed
anew) and revoking one (its grant gone, the documents signed by a new CA that the old documents fail against); and
its refusals: an existing folder (left untouched), bad arguments, one line and exit 2."""

import os
import subprocess
import tempfile
import unittest
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = os.path.join(ROOT, "tools", "dds_security_setup.sh")
ROLES = ("vehicle", "ground", "observer")
ENCLAVE = ["cert.pem", "governance.p7s", "identity_ca.cert.pem", "key.pem", "permissions.p7s",
           "permissions_ca.cert.pem"]
DOMAIN_RULE = ["domains", "allow_unauthenticated_participants", "enable_join_access_control",
               "discovery_protection_kind", "liveliness_protection_kind", "rtps_protection_kind", "topic_access_rules"]
TOPIC_RULE = ["topic_expression", "enable_discovery_protection", "enable_liveliness_protection",
              "enable_read_access_control", "enable_write_access_control", "metadata_protection_kind",
              "data_protection_kind"]


def run(*args):
    return subprocess.run(["bash", TOOL, *args], capture_output=True, text=True, timeout=120, check=False)


def openssl(*args):
    return subprocess.run(["openssl", *args], capture_output=True, text=True, timeout=60, check=False)


def subject(cert):
    out = openssl("x509", "-noout", "-subject", "-nameopt", "RFC2253", "-in", cert).stdout.strip()
    return out.removeprefix("subject=")


def topics(rule, kind):
    return sorted(t.text for t in rule.findall(f"{kind}/topics/topic"))


class DdsSecuritySetup(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.out = os.path.join(cls.tmp.name, "sec")
        cls.proc = run(cls.out, "--namespace", "fleet/quad7", "--domain", "42")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def path(self, *parts):
        return os.path.join(self.out, *parts)

    def enclave(self, name, *parts):
        return os.path.join(self.out, "enclaves", name, *parts)

    def test_MakesTheFolderWholeWithOneEnclavePerParticipant(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        self.assertEqual(sorted(os.listdir(self.tmp.name)), ["sec"])  # no .partial left
        self.assertEqual(sorted(os.listdir(self.out)),
                         ["ca", "enclaves", "governance.xml", "permissions.xml", "roster", "settings"])
        self.assertEqual(sorted(os.listdir(self.path("ca"))), ["ca.key", "ca.pem"])
        self.assertEqual(sorted(os.listdir(self.path("enclaves"))), sorted(ROLES + ("expired", "stranger")))
        for name in ROLES + ("expired", "stranger"):
            self.assertEqual(sorted(os.listdir(self.enclave(name))), ENCLAVE, name)
            self.assertEqual(os.stat(self.enclave(name, "key.pem")).st_mode & 0o077, 0, "keys: the owner's only")
        self.assertEqual(os.stat(self.path("ca", "ca.key")).st_mode & 0o077, 0)

    def test_IdentitiesVerifyAgainstTheirCaAndOnlyTheirs(self):
        ca = self.path("ca", "ca.pem")
        for name in ROLES:
            with open(self.enclave(name, "identity_ca.cert.pem"), encoding="utf-8") as f, \
                    open(ca, encoding="utf-8") as g:
                self.assertEqual(f.read(), g.read(), name)
            r = openssl("verify", "-CAfile", self.enclave(name, "identity_ca.cert.pem"), self.enclave(name, "cert.pem"))
            self.assertEqual(r.returncode, 0, name + r.stdout + r.stderr)
        stranger = self.enclave("stranger", "cert.pem")
        self.assertNotEqual(openssl("verify", "-CAfile", ca, stranger).returncode, 0)
        own = openssl("verify", "-CAfile", self.enclave("stranger", "identity_ca.cert.pem"), stranger)
        self.assertEqual(own.returncode, 0, own.stderr)
        expired = openssl("verify", "-CAfile", ca, self.enclave("expired", "cert.pem"))
        self.assertNotEqual(expired.returncode, 0)
        self.assertIn("expired", expired.stdout + expired.stderr)

    def test_EachKeyMatchesItsCertificate(self):
        for name in ROLES + ("stranger",):
            cert_pub = openssl("x509", "-noout", "-pubkey", "-in", self.enclave(name, "cert.pem")).stdout
            key_pub = openssl("pkey", "-pubout", "-in", self.enclave(name, "key.pem")).stdout
            self.assertTrue(cert_pub.startswith("-----BEGIN PUBLIC KEY-----"), name)
            self.assertEqual(cert_pub, key_pub, name)

    def verify(self, signed, ca):
        return openssl("smime", "-verify", "-text", "-in", signed, "-CAfile", ca)

    def test_TheDocumentsAreSignedByTheEnclavesCaAndATouchedOneFails(self):
        for name in ROLES + ("expired",):
            for doc in ("governance", "permissions"):
                r = self.verify(self.enclave(name, f"{doc}.p7s"), self.enclave(name, "permissions_ca.cert.pem"))
                self.assertEqual(r.returncode, 0, r.stderr)
                with open(self.path(f"{doc}.xml"), encoding="utf-8") as f:
                    self.assertEqual(r.stdout.replace("\r\n", "\n").strip(), f.read().strip(), f"{name}/{doc}")
        for doc in ("governance", "permissions"):
            signed = self.enclave("vehicle", f"{doc}.p7s")
            with open(signed, encoding="utf-8") as f:
                text = f.read()
            self.assertIn("<id>42</id>", text, f"{doc}: the signed text is the document")
            touched = os.path.join(self.tmp.name, f"{doc}_touched.p7s")
            with open(touched, "w", encoding="utf-8") as f:
                f.write(text.replace("<id>42</id>", "<id>43</id>", 1))
            self.assertNotEqual(self.verify(touched, self.path("ca", "ca.pem")).returncode, 0,
                                f"{doc}: a changed document must not verify")
            os.remove(touched)
            other = self.verify(signed, self.enclave("stranger", "permissions_ca.cert.pem"))
            self.assertNotEqual(other.returncode, 0, f"{doc}: signed by this CA, not the stranger's")
        theirs = self.enclave("stranger", "permissions.p7s")
        mine = self.verify(theirs, self.enclave("stranger", "permissions_ca.cert.pem"))
        self.assertEqual(mine.returncode, 0, mine.stderr)
        self.assertIn("CN=funnelfc-stranger", mine.stdout)
        self.assertNotEqual(self.verify(theirs, self.path("ca", "ca.pem")).returncode, 0,
                            "the stranger's permissions are not this CA's")

    def test_TheGovernanceProtectsDiscoveryAndEncryptsTheCommandInTheOrderFastDdsReads(self):
        root = ET.parse(self.path("governance.xml")).getroot()
        rules = root.findall("domain_access_rules/domain_rule")
        self.assertEqual(len(rules), 1)
        rule = rules[0]
        self.assertEqual([c.tag for c in rule], DOMAIN_RULE)
        self.assertEqual(rule.findtext("domains/id"), "42")
        self.assertEqual(rule.findtext("allow_unauthenticated_participants"), "false")
        self.assertEqual(rule.findtext("enable_join_access_control"), "true")
        self.assertEqual(rule.findtext("discovery_protection_kind"), "ENCRYPT")
        self.assertEqual(rule.findtext("liveliness_protection_kind"), "ENCRYPT")
        by_topic = {}
        for t in rule.findall("topic_access_rules/topic_rule"):
            self.assertEqual([c.tag for c in t], TOPIC_RULE)
            by_topic[t.findtext("topic_expression")] = t
        self.assertEqual(list(by_topic), ["rt/fleet/quad7/command", "rt/fleet/quad7/telemetry",
                                          "rt/fleet/quad7/status", "*"])  # the first match wins: "*" last
        # The DATA submessage, payload included, is encrypted (command) or signed (telemetry, status); payload
        # protection on top is off (Fast DDS 2.9 cannot decode the reliable topics' protected payloads).
        self.assertEqual(by_topic["rt/fleet/quad7/command"].findtext("metadata_protection_kind"), "ENCRYPT")
        self.assertEqual(by_topic["rt/fleet/quad7/telemetry"].findtext("metadata_protection_kind"), "SIGN")
        self.assertEqual(by_topic["rt/fleet/quad7/status"].findtext("metadata_protection_kind"), "SIGN")
        self.assertEqual(rule.findtext("rtps_protection_kind"), "SIGN")
        for t in by_topic.values():
            self.assertEqual(t.findtext("data_protection_kind"), "NONE")
            self.assertEqual(t.findtext("enable_read_access_control"), "true")
            self.assertEqual(t.findtext("enable_write_access_control"), "true")

    def test_PermissionsGrantEachRoleWhatItNeedsUnderItsCertificatesSubject(self):
        root = ET.parse(self.path("permissions.xml")).getroot()
        grants = {g.get("name"): g for g in root.findall("permissions/grant")}
        self.assertEqual(sorted(grants), sorted(ROLES))
        ns = "rt/fleet/quad7/"
        want = {"vehicle": ([ns + "status", ns + "telemetry"], [ns + "command"]),
                "ground": ([ns + "command"], [ns + "status", ns + "telemetry"]),
                "observer": ([], [ns + "status", ns + "telemetry"])}
        for role, g in grants.items():
            self.assertEqual([c.tag for c in g], ["subject_name", "validity", "allow_rule", "default"], role)
            self.assertEqual(g.findtext("subject_name"), subject(self.enclave(role, "cert.pem")), role)
            self.assertIn(f"CN=funnelfc-{role}", g.findtext("subject_name"))
            self.assertEqual(g.findtext("default"), "DENY")
            self.assertLess(g.findtext("validity/not_before"), g.findtext("validity/not_after"))
            allow = g.find("allow_rule")
            self.assertEqual(allow.findtext("domains/id"), "42")
            self.assertEqual((topics(allow, "publish"), topics(allow, "subscribe")), want[role], role)

    def test_AnExistingFolderIsRefusedAndLeftAsItWas(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        with open(self.path("ca", "ca.pem"), encoding="utf-8") as f:
            before = f.read()
        r = run(self.out)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn("exists", r.stderr)
        with open(self.path("ca", "ca.pem"), encoding="utf-8") as f:
            self.assertEqual(f.read(), before)

    def test_BadArgumentsAreOneLineAndExit2WithNothingWritten(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "x")
            for args, field in (((out, "--namespace", "bad-ns"), "--namespace"),
                                ((out, "--namespace", "a__b"), "--namespace"),
                                ((out, "--domain", "233"), "--domain"),
                                ((out, "--domain", "-1"), "--domain"),
                                ((out, "--days", "0"), "--days"),
                                ((out, "--colour", "1"), "--colour"),
                                ((), "OUT")):
                r = run(*args)
                self.assertEqual(r.returncode, 2, args)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertIn(field, r.stderr)
            self.assertEqual(os.listdir(tmp), [])



def verifies(document, ca):
    return openssl("smime", "-verify", "-text", "-in", document, "-CAfile", ca, "-out", os.devnull).returncode == 0


class EnrolAndRevoke(unittest.TestCase):
    """Each test changes a set of its own."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.out = os.path.join(self.tmp.name, "sec")
        self.assertEqual(run(self.out, "--namespace", "quad3", "--domain", "5").returncode, 0)

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, *parts):
        return os.path.join(self.out, *parts)

    def grants(self):
        root = ET.parse(self.path("permissions.xml")).getroot()
        return {g.get("name"): g for g in root.findall("permissions/grant")}

    def test_AnEnrolledStationGetsItsRolesGrantAndEveryEnclaveTheNewDocument(self):
        r = run(self.out, "--enrol", "ground2", "--role", "ground")
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run(self.out, "--enrol", "tablet", "--role", "observer", "--days", "30")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(os.listdir(self.tmp.name)), ["sec"])  # no .partial or .old left
        self.assertEqual(sorted(os.listdir(self.path("enclaves", "ground2"))), ENCLAVE)
        grants = self.grants()
        self.assertEqual(sorted(grants), ["ground", "ground2", "observer", "tablet", "vehicle"])
        self.assertEqual(grants["ground2"].findtext("subject_name"),
                         subject(self.path("enclaves", "ground2", "cert.pem")))
        self.assertEqual(topics(grants["ground2"], "allow_rule/publish"), ["rt/quad3/command"])
        self.assertEqual(topics(grants["ground2"], "allow_rule/subscribe"), ["rt/quad3/status", "rt/quad3/telemetry"])
        self.assertEqual(topics(grants["tablet"], "allow_rule/publish"), [])
        # a ROS 2 node: an observer with the topics rcl creates for itself, wildcards kept as written
        self.assertEqual(run(self.out, "--enrol", "rviz", "--role", "ros2").returncode, 0)
        ros2 = self.grants()["rviz"]
        self.assertEqual(topics(ros2, "allow_rule/publish"),
                         ["ros_discovery_info", "rr/*", "rt/parameter_events", "rt/rosout"])
        self.assertEqual(topics(ros2, "allow_rule/subscribe"),
                         ["ros_discovery_info", "rq/*", "rt/parameter_events", "rt/quad3/status",
                          "rt/quad3/telemetry"])
        self.assertEqual(grants["tablet"].findtext("allow_rule/domains/id"), "5")
        ca = self.path("ca", "ca.pem")
        self.assertEqual(openssl("verify", "-CAfile", ca, self.path("enclaves", "ground2", "cert.pem")).returncode, 0)
        with open(self.path("permissions.xml"), encoding="utf-8") as f:
            document = f.read()
        for name in ("vehicle", "ground", "observer", "ground2", "tablet", "rviz"):
            p7s = self.path("enclaves", name, "permissions.p7s")
            self.assertTrue(verifies(p7s, ca), name)
            signed = openssl("smime", "-verify", "-text", "-in", p7s, "-CAfile", ca, "-noverify").stdout
            self.assertEqual(signed.replace("\r\n", "\n"), document, name)

    def test_ARevokedStationsDocumentsFailAgainstTheNewDocumentCa(self):
        old = self.path("enclaves", "ground", "permissions.p7s")
        with open(old, encoding="utf-8") as f:
            old_document = f.read()
        r = run(self.out, "--revoke", "ground")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(self.grants()), ["observer", "vehicle"])
        self.assertFalse(os.path.exists(self.path("enclaves", "ground")))
        self.assertTrue(os.path.isfile(self.path("revoked", "ground", "cert.pem")))
        new_ca = self.path("permissions_ca", "ca.pem")
        self.assertEqual(os.stat(self.path("permissions_ca", "ca.key")).st_mode & 0o077, 0)
        for name in ("vehicle", "observer", "expired"):
            with open(self.path("enclaves", name, "permissions_ca.cert.pem"), encoding="utf-8") as f, \
                    open(new_ca, encoding="utf-8") as g:
                self.assertEqual(f.read(), g.read(), name)
            self.assertTrue(verifies(self.path("enclaves", name, "governance.p7s"), new_ca), name)
            self.assertTrue(verifies(self.path("enclaves", name, "permissions.p7s"), new_ca), name)
        # what the revoked station still holds is signed by the old CA: the remaining ones refuse it
        with open(self.path("revoked", "ground", "permissions.p7s"), encoding="utf-8") as f:
            self.assertEqual(f.read(), old_document)
        self.assertFalse(verifies(self.path("revoked", "ground", "permissions.p7s"), new_ca))
        # enrolling after a revocation signs with the new CA; identities still come from the first one
        self.assertEqual(run(self.out, "--enrol", "ground3", "--role", "ground").returncode, 0)
        self.assertTrue(verifies(self.path("enclaves", "ground3", "permissions.p7s"), new_ca))
        self.assertEqual(openssl("verify", "-CAfile", self.path("ca", "ca.pem"),
                                 self.path("enclaves", "ground3", "cert.pem")).returncode, 0)

    def test_BadChangesAreOneLineAndExit2WithNothingChanged(self):
        before = {}
        for root, _, files in os.walk(self.out):
            for name in files:
                with open(os.path.join(root, name), "rb") as f:
                    before[os.path.join(root, name)] = f.read()
        for args, field in (((self.out, "--enrol", "ground", "--role", "ground"), "--enrol"),
                            ((self.out, "--enrol", "Bad Name", "--role", "ground"), "--enrol"),
                            ((self.out, "--enrol", "g2", "--role", "vehicle"), "--role"),
                            ((self.out, "--enrol", "g2"), "--role"),
                            ((self.out, "--enrol", "g2", "--role", "ground", "--namespace", "x"), "--namespace"),
                            ((self.out, "--revoke", "nobody"), "--revoke"),
                            ((self.out, "--revoke", "vehicle"), "--revoke"),
                            ((self.out, "--revoke", "ground", "--role", "ground"), "--role"),
                            ((self.out, "--revoke", "ground", "--enrol", "g2"), "--enrol"),
                            ((os.path.join(self.tmp.name, "none"), "--revoke", "ground"), "roster")):
            r = run(*args)
            self.assertEqual(r.returncode, 2, args)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn(field, r.stderr)
        after = {}
        for root, _, files in os.walk(self.out):
            for name in files:
                with open(os.path.join(root, name), "rb") as f:
                    after[os.path.join(root, name)] = f.read()
        self.assertEqual(after, before)
        self.assertEqual(sorted(os.listdir(self.tmp.name)), ["sec"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
