#!/usr/bin/python3
"""tools/dds_security_setup.sh: the CA and the identities (vehicle, ground and observer verify against the CA; the
stranger only against its own; the expired one not at all), governance and permissions signed so that openssl's
S/MIME check (the builtin Access-Permissions plugin's) passes and fails once a byte is changed, the permissions'
subjects taken from the certificates with the grants the roles need, the documents' element order as Fast DDS 2.9
parses it; and its refusals: an existing folder (left untouched), a bad namespace or domain, one line and exit 2."""

import os
import subprocess
import tempfile
import unittest
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = os.path.join(ROOT, "tools", "dds_security_setup.sh")
ROLES = ("vehicle", "ground", "observer")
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

    def test_MakesTheFolderWholeWithNothingLeftBeside(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        self.assertEqual(sorted(os.listdir(self.tmp.name)), ["sec"])  # no .partial left
        for f in ("ca.pem", "ca.key", "governance.xml", "governance.p7s", "permissions.xml", "permissions.p7s"):
            self.assertTrue(os.path.isfile(self.path(f)), f)
        for role in ROLES + ("stranger", "expired"):
            for f in ("cert.pem", "key.pem"):
                self.assertTrue(os.path.isfile(self.path(role, f)), f"{role}/{f}")
        self.assertEqual(os.stat(self.path("vehicle", "key.pem")).st_mode & 0o077, 0, "keys readable by the owner only")

    def test_IdentitiesVerifyAgainstTheirCaAndOnlyTheirs(self):
        ca = self.path("ca.pem")
        for role in ROLES:
            r = openssl("verify", "-CAfile", ca, self.path(role, "cert.pem"))
            self.assertEqual(r.returncode, 0, role + r.stdout + r.stderr)
        self.assertNotEqual(openssl("verify", "-CAfile", ca, self.path("stranger", "cert.pem")).returncode, 0)
        own = openssl("verify", "-CAfile", self.path("stranger", "ca.pem"), self.path("stranger", "cert.pem"))
        self.assertEqual(own.returncode, 0, own.stderr)
        self.assertFalse(os.path.exists(self.path("stranger", "ca.key")), "the stranger's CA key is not kept")
        expired = openssl("verify", "-CAfile", ca, self.path("expired", "cert.pem"))
        self.assertNotEqual(expired.returncode, 0)
        self.assertIn("expired", expired.stdout + expired.stderr)

    def test_EachKeyMatchesItsCertificate(self):
        for role in ROLES:
            cert_pub = openssl("x509", "-noout", "-pubkey", "-in", self.path(role, "cert.pem")).stdout
            key_pub = openssl("pkey", "-pubout", "-in", self.path(role, "key.pem")).stdout
            self.assertTrue(cert_pub.startswith("-----BEGIN PUBLIC KEY-----"), role)
            self.assertEqual(cert_pub, key_pub, role)

    def test_TheDocumentsAreSignedByTheCaAndATouchedOneFails(self):
        for doc in ("governance", "permissions"):
            signed = self.path(f"{doc}.p7s")
            r = openssl("smime", "-verify", "-text", "-in", signed, "-CAfile", self.path("ca.pem"))
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(self.path(f"{doc}.xml"), encoding="utf-8") as f:
                self.assertEqual(r.stdout.replace("\r\n", "\n").strip(), f.read().strip())
            with open(signed, encoding="utf-8") as f:
                text = f.read()
            self.assertIn("<id>42</id>", text, f"{doc}: the signed text is the document")
            touched = os.path.join(self.tmp.name, f"{doc}_touched.p7s")
            with open(touched, "w", encoding="utf-8") as f:
                f.write(text.replace("<id>42</id>", "<id>43</id>", 1))
            r = openssl("smime", "-verify", "-text", "-in", touched, "-CAfile", self.path("ca.pem"), "-out", os.devnull)
            self.assertNotEqual(r.returncode, 0, f"{doc}: a changed document must not verify")
            os.remove(touched)
            other = openssl("smime", "-verify", "-text", "-in", signed, "-CAfile", self.path("stranger", "ca.pem"),
                            "-out", os.devnull)
            self.assertNotEqual(other.returncode, 0, f"{doc}: signed by this CA, not the stranger's")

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
        self.assertEqual(sorted(by_topic), ["rt/fleet/quad7/command", "rt/fleet/quad7/status",
                                            "rt/fleet/quad7/telemetry"])
        self.assertEqual(by_topic["rt/fleet/quad7/command"].findtext("data_protection_kind"), "ENCRYPT")
        for t in by_topic.values():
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
            self.assertEqual(g.findtext("subject_name"), subject(self.path(role, "cert.pem")), role)
            self.assertIn(f"CN=funnelfc-{role}", g.findtext("subject_name"))
            self.assertEqual(g.findtext("default"), "DENY")
            self.assertLess(g.findtext("validity/not_before"), g.findtext("validity/not_after"))
            allow = g.find("allow_rule")
            self.assertEqual(allow.findtext("domains/id"), "42")
            self.assertEqual((topics(allow, "publish"), topics(allow, "subscribe")), want[role], role)

    def test_AnExistingFolderIsRefusedAndLeftAsItWas(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        with open(self.path("ca.pem"), encoding="utf-8") as f:
            before = f.read()
        r = run(self.out)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn("exists", r.stderr)
        with open(self.path("ca.pem"), encoding="utf-8") as f:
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


if __name__ == "__main__":
    unittest.main(verbosity=2)
