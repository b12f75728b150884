#!/usr/bin/env bash
# DDS Security material for funnelfc (OMG DDS Security 1.1 as Fast DDS 2.9's builtin plugins read it), made with
# openssl: one CA that signs the identities and the documents, the identities, and the signed governance and
# permissions documents for one vehicle namespace and DDS domain.
#
#   tools/dds_security_setup.sh OUT [--namespace quad0] [--domain 0] [--days 365]
#
# OUT (must not exist; written beside as OUT.partial and renamed into place when complete) holds one enclave per
# participant with the file names of a ROS 2 (SROS 2) enclave, so that a participant takes one folder:
# identity_ca.cert.pem, cert.pem, key.pem, permissions_ca.cert.pem, governance.p7s, permissions.p7s.
#   ca/ca.pem, ca/ca.key                  the CA (ECDSA P-256), identity CA and permissions CA at once; its key stays
#                                         here, to enrol another identity or sign new permissions
#   governance.xml, permissions.xml       the documents as signed (each enclave's .p7s carries them)
#   enclaves/vehicle, ground, observer    identities CN=funnelfc-<name> of the CA, the documents signed by it
#   enclaves/expired                      an identity of the CA whose certificate has expired
#   enclaves/stranger                     an identity, a CA and documents of its own (everything allowed to itself):
#                                         trusted by nobody else
# The governance protects discovery and liveliness, encrypts rt/<ns>/command and signs telemetry and status, with
# access control on all three topics. The permissions: vehicle writes telemetry and status and reads command;
# ground writes command and reads telemetry and status; observer reads telemetry and status; everything else is
# denied. Subjects are read from the certificates (RFC 2253), never typed. Certificates are made when needed
# (tests, a user's set-up), never committed.
set -euo pipefail

fail() {
  echo "dds_security_setup: $*" >&2
  exit 2
}

out=""
ns="quad0"
domain=0
days=365
while [[ $# -gt 0 ]]; do
  case "$1" in
    --namespace) ns="${2:-}"; shift 2 || fail "--namespace: value missing" ;;
    --domain) domain="${2:-}"; shift 2 || fail "--domain: value missing" ;;
    --days) days="${2:-}"; shift 2 || fail "--days: value missing" ;;
    -h | --help) sed -n '2,22p' "$0"; exit 0 ;;
    -*) fail "$1: unknown option (expected --namespace, --domain, --days)" ;;
    *) [[ -z "$out" ]] || fail "$1: one output folder only (already $out)"; out="$1"; shift ;;
  esac
done
[[ -n "$out" ]] || fail "OUT: missing (usage: tools/dds_security_setup.sh OUT [--namespace NS] [--domain N])"
[[ ! -e "$out" ]] || fail "$out: exists (expected a new folder; nothing was changed)"
# The namespace's rule is the DDS tools' (funnelfc::dds::namespaceError): ROS 2 name tokens joined by '/'.
[[ "$ns" =~ ^[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$ && "$ns" != *__* && ${#ns} -le 64 ]] ||
  fail "--namespace: value '$ns' is not allowed (expected ROS 2 name tokens joined by '/', at most 64 characters)"
[[ "$domain" =~ ^[0-9]+$ ]] && ((domain <= 232)) || fail "--domain: value '$domain' is not allowed (expected 0..232)"
[[ "$days" =~ ^[0-9]+$ ]] && ((days >= 1 && days <= 36500)) ||
  fail "--days: value '$days' is not allowed (expected 1..36500)"
command -v openssl > /dev/null || fail "openssl: not found (bash tools/setup.sh installs it)"

out="$(realpath -m "$out")"
work="$out.partial"
rm -rf "$work"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
cd "$work"

quiet() { "$@" > /dev/null 2>&1 || fail "openssl failed: $*"; }

# A CA: ECDSA P-256, self-signed. Its keyUsage names digitalSignature: it signs the documents (S/MIME) too.
make_ca() { # dir cn
  mkdir -p "$1"
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "$1/ca.key"
  quiet openssl req -x509 -new -key "$1/ca.key" -sha256 -days "$days" -subj "/O=funnelfc/CN=$2" -out "$1/ca.pem" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
}

# An identity of the CA in @p ca: key.pem and cert.pem in @p dir, valid for @p valid_days (-1: already expired).
make_identity() { # dir ca cn valid_days
  mkdir -p "$1"
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "$1/key.pem"
  quiet openssl req -new -key "$1/key.pem" -subj "/O=funnelfc/CN=$3" -out "$1/req.csr"
  quiet openssl x509 -req -in "$1/req.csr" -CA "$2/ca.pem" -CAkey "$2/ca.key" -CAcreateserial -sha256 \
    -days "$4" -out "$1/cert.pem"
  rm -f "$1/req.csr"
}

subject() { openssl x509 -noout -subject -nameopt RFC2253 -in "$1" | sed 's/^subject=//'; }

make_ca ca funnelfc-ca
for name in vehicle ground observer; do
  make_identity "enclaves/$name" ca "funnelfc-$name" "$days"
done
make_identity enclaves/expired ca funnelfc-expired -1
make_ca stranger_ca funnelfc-stranger-ca
make_identity enclaves/stranger stranger_ca funnelfc-stranger "$days"
rm -f ca/*.srl stranger_ca/*.srl
telemetry="rt/$ns/telemetry"
status="rt/$ns/status"
cmd="rt/$ns/command"
not_before="$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)"  # a day back: clocks differ
not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"

topic_rule() { # topic data_protection
  cat << EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$2</data_protection_kind>
        </topic_rule>
EOF
}

cat > governance.xml << EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id>$domain</id>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
$(topic_rule "$cmd" ENCRYPT)
$(topic_rule "$telemetry" SIGN)
$(topic_rule "$status" SIGN)
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF

grant() { # name subject publish_topics subscribe_topics
  local pub="" sub="" t
  for t in $3; do pub+="              <topic>$t</topic>"$'\n'; done
  for t in $4; do sub+="              <topic>$t</topic>"$'\n'; done
  cat << EOF
    <grant name="$1">
      <subject_name>$2</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id>$domain</id>
        </domains>
EOF
  if [[ -n "$pub" ]]; then
    printf '        <publish>\n          <topics>\n%s          </topics>\n        </publish>\n' "$pub"
  fi
  if [[ -n "$sub" ]]; then
    printf '        <subscribe>\n          <topics>\n%s          </topics>\n        </subscribe>\n' "$sub"
  fi
  cat << EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
EOF
}

# A permissions document around the grants given as arguments.
permissions_document() {
  cat << EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
EOF
  printf '%s\n' "$@"
  printf '  </permissions>\n</dds>\n'
}

permissions_document \
  "$(grant vehicle "$(subject enclaves/vehicle/cert.pem)" "$telemetry $status" "$cmd")" \
  "$(grant ground "$(subject enclaves/ground/cert.pem)" "$cmd" "$telemetry $status")" \
  "$(grant observer "$(subject enclaves/observer/cert.pem)" "" "$telemetry $status")" > permissions.xml
# The stranger's own permissions: itself, everything on this namespace (what a stranger would grant itself).
permissions_document \
  "$(grant stranger "$(subject enclaves/stranger/cert.pem)" "$telemetry $status $cmd" "$telemetry $status $cmd")" \
  > stranger_permissions.xml

# S/MIME with the text header (-text): what the builtin Access-Permissions plugin verifies against its CA.
sign() { # document.xml ca_dir out.p7s
  quiet openssl smime -sign -text -in "$1" -out "$3" -signer "$2/ca.pem" -inkey "$2/ca.key"
  quiet openssl smime -verify -text -in "$3" -CAfile "$2/ca.pem" -out /dev/null
}
for name in vehicle ground observer expired stranger; do
  ca_dir=ca
  permissions=permissions.xml
  if [[ "$name" == stranger ]]; then
    ca_dir=stranger_ca
    permissions=stranger_permissions.xml
  fi
  e="enclaves/$name"
  cp "$ca_dir/ca.pem" "$e/identity_ca.cert.pem"
  cp "$ca_dir/ca.pem" "$e/permissions_ca.cert.pem"
  sign governance.xml "$ca_dir" "$e/governance.p7s"
  sign "$permissions" "$ca_dir" "$e/permissions.p7s"
done
rm -rf stranger_ca stranger_permissions.xml
chmod 600 ca/ca.key enclaves/*/key.pem

cd - > /dev/null
mv "$work" "$out"
trap - EXIT
echo "dds_security_setup: $out (enclaves vehicle ground observer expired stranger; governance and permissions" \
  "for rt/$ns/*, domain $domain)"
