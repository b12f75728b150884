#!/usr/bin/env bash
# DDS Security material for funnelfc (OMG DDS Security 1.1 as Fast DDS 2.9's builtin plugins read it), made with
# openssl: one CA that signs the identities and the documents, the identities, and the signed governance and
# permissions documents for one vehicle namespace and DDS domain.
#
#   tools/dds_security_setup.sh OUT [--namespace quad0] [--domain 0] [--days 365]
#   tools/dds_security_setup.sh OUT --enrol NAME --role ground|observer|ros2 [--days 365]
#   tools/dds_security_setup.sh OUT --revoke NAME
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
#   roster                                "name role" of every participant the permissions grant, settings: the
#                                         namespace, domain and validity the documents were made for
# --enrol NAME adds an identity CN=funnelfc-NAME of the CA with the grant of its role (ground: command, read
# telemetry and status; observer: read only; ros2: read, with the topics a ROS 2 node creates for itself) and signs
# the permissions anew; every enclave gets the new document
# (the others keep working with their old one too). --revoke NAME removes NAME's grant and its enclave (kept in
# revoked/NAME) and signs the documents with a new document CA (permissions_ca/), given to every remaining
# enclave: the revoked station's documents, signed by the old CA, are then refused by all who remain. Both change
# OUT as a whole: a copy is changed beside it and swapped in when complete.
# The governance protects discovery and liveliness, encrypts rt/<ns>/command and signs telemetry and status, with
# access control on all three topics and on every other one (a last rule "*": what the permissions do not grant is
# denied). The protection is the submessage's (metadata_protection_kind: the DATA submessage, payload included, is
# encrypted or signed end to end between the two participants); payload protection on top (data_protection_kind)
# is NONE, because Fast DDS 2.9 then fails to decode the reliable topics' samples ("Error decoding encoded
# payload"): status and commands never arrive. The permissions: vehicle writes telemetry and status and reads
# command; ground writes command and reads telemetry and status; observer reads telemetry and status; everything
# else is denied. Subjects are read from the certificates (RFC 2253), never typed. Certificates are made when
# needed (tests, a user's set-up), never committed.
set -euo pipefail

fail() {
  echo "dds_security_setup: $*" >&2
  exit 2
}

out=""
ns="quad0"
domain=0
days=365
enrol=""
role=""
revoke=""
given=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --namespace) ns="${2:-}"; given+=(--namespace); shift 2 || fail "--namespace: value missing" ;;
    --domain) domain="${2:-}"; given+=(--domain); shift 2 || fail "--domain: value missing" ;;
    --days) days="${2:-}"; shift 2 || fail "--days: value missing" ;;
    --enrol) enrol="${2:-}"; shift 2 || fail "--enrol: value missing" ;;
    --role) role="${2:-}"; shift 2 || fail "--role: value missing" ;;
    --revoke) revoke="${2:-}"; shift 2 || fail "--revoke: value missing" ;;
    -h | --help) sed -n '2,37p' "$0"; exit 0 ;;
    -*) fail "$1: unknown option (expected --namespace, --domain, --days, --enrol, --role, --revoke)" ;;
    *) [[ -z "$out" ]] || fail "$1: one output folder only (already $out)"; out="$1"; shift ;;
  esac
done
[[ -n "$out" ]] || fail "OUT: missing (usage: tools/dds_security_setup.sh OUT [--namespace NS] [--domain N])"
mode=create
if [[ -n "$enrol" || -n "$revoke" ]]; then
  [[ -z "$enrol" || -z "$revoke" ]] || fail "--enrol, --revoke: one at a time"
  ((${#given[@]} == 0)) || fail "${given[0]}: only when OUT is made (the documents keep the namespace and domain)"
  mode=change
  [[ -d "$out" && -f "$out/roster" ]] || fail "$out: not a folder of tools/dds_security_setup.sh (no roster)"
  if [[ -n "$enrol" ]]; then
    [[ "$enrol" =~ ^[a-z][a-z0-9_-]{0,31}$ ]] ||
      fail "--enrol: value '$enrol' is not allowed (expected a name of [a-z0-9_-], at most 32 characters)"
    [[ "$role" == ground || "$role" == observer || "$role" == ros2 ]] ||
      fail "--role: value '$role' is not allowed (expected ground, observer or ros2)"
    [[ ! -e "$out/enclaves/$enrol" ]] || fail "--enrol: value '$enrol' is not allowed (enclaves/$enrol exists)"
  else
    [[ -z "$role" ]] || fail "--role: only with --enrol"
    grep -q "^$revoke " "$out/roster" 2> /dev/null ||
      fail "--revoke: value '$revoke' is not allowed (not in $out/roster)"
    [[ "$revoke" != vehicle ]] || fail "--revoke: value 'vehicle' is not allowed (the vehicle's grant stays)"
  fi
else
  [[ -z "$role" ]] || fail "--role: only with --enrol"
  [[ ! -e "$out" ]] || fail "$out: exists (expected a new folder; nothing was changed)"
fi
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
if [[ "$mode" == create ]]; then
  mkdir -p "$work"
else
  cp -a "$out" "$work"
fi
trap 'rm -rf "$work"' EXIT
cd "$work"

quiet() { "$@" > /dev/null 2>&1 || fail "openssl failed: $*"; }

# A CA: ECDSA P-256, self-signed. Its keyUsage names digitalSignature: it signs the documents (S/MIME) too.
make_ca() { # dir cn
  mkdir -p "$1"
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "$1/ca.key"
  quiet openssl req -x509 -new -key "$1/ca.key" -sha256 -days "$days" -subj "/O=funnelfc/CN=$2" -out "$1/ca.pem" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
  rm -f "$1"/*.srl
}

# An identity of the CA in @p ca: key.pem and cert.pem in @p dir, valid for @p valid_days (-1: already expired).
make_identity() { # dir ca cn valid_days
  mkdir -p "$1"
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "$1/key.pem"
  quiet openssl req -new -key "$1/key.pem" -subj "/O=funnelfc/CN=$3" -out "$1/req.csr"
  quiet openssl x509 -req -in "$1/req.csr" -CA "$2/ca.pem" -CAkey "$2/ca.key" -CAcreateserial -sha256 \
    -days "$4" -out "$1/cert.pem"
  rm -f "$1/req.csr" "$2"/*.srl
  cp "$2/ca.pem" "$1/identity_ca.cert.pem"
}

subject() { openssl x509 -noout -subject -nameopt RFC2253 -in "$1" | sed 's/^subject=//'; }

if [[ "$mode" == change ]]; then  # the namespace and domain the documents were made for
  ns="$(awk '$1 == "namespace" { print $2 }' settings)"
  domain="$(awk '$1 == "domain" { print $2 }' settings)"
fi
telemetry="rt/$ns/telemetry"
status="rt/$ns/status"
cmd="rt/$ns/command"
not_before="$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)"  # a day back: clocks differ
not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"

topic_rule() { # topic protection
  cat << EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
EOF
}

grant() { # name subject publish_topics subscribe_topics not_before not_after
  local - pub="" sub="" t
  set -f  # topic expressions may hold wildcards: words, not file names
  for t in $3; do pub+="              <topic>$t</topic>"$'\n'; done
  for t in $4; do sub+="              <topic>$t</topic>"$'\n'; done
  cat << EOF
    <grant name="$1">
      <subject_name>$2</subject_name>
      <validity>
        <not_before>$5</not_before>
        <not_after>$6</not_after>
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

# A role's grant for enclave @p name: the vehicle writes telemetry and status and reads commands, a ground station
# the reverse, an observer only reads; a ROS 2 node (ros2) reads as an observer and has the topics every ROS 2 node
# (rcl, rmw_fastrtps) creates for itself: rosout, the graph, parameter events, its services.
role_grant() { # name role not_before not_after
  local s
  s="$(subject "enclaves/$1/cert.pem")"
  case "$2" in
    vehicle) grant "$1" "$s" "$telemetry $status" "$cmd" "$3" "$4" ;;
    ground) grant "$1" "$s" "$cmd" "$telemetry $status" "$3" "$4" ;;
    observer) grant "$1" "$s" "" "$telemetry $status" "$3" "$4" ;;
    ros2) grant "$1" "$s" "rt/rosout ros_discovery_info rt/parameter_events rr/*" \
      "$telemetry $status ros_discovery_info rt/parameter_events rq/*" "$3" "$4" ;;
  esac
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

# permissions.xml: one grant per line of the roster ("name role not_before not_after").
roster_permissions() {
  local grants=() name r nb na
  while read -r name r nb na; do
    grants+=("$(role_grant "$name" "$r" "$nb" "$na")")
  done < roster
  permissions_document "${grants[@]}" > permissions.xml
}

# S/MIME with the text header (-text): what the builtin Access-Permissions plugin verifies against its CA.
sign() { # document.xml ca_dir out.p7s
  quiet openssl smime -sign -text -in "$1" -out "$3" -signer "$2/ca.pem" -inkey "$2/ca.key"
  quiet openssl smime -verify -text -in "$3" -CAfile "$2/ca.pem" -out /dev/null
}

# The documents into every enclave of the roster (and the expired one): signed by the document CA, which is the
# CA until a revocation made one of its own (permissions_ca/).
sign_documents() {
  local docs_ca=ca name e
  [[ ! -d permissions_ca ]] || docs_ca=permissions_ca
  for name in $(awk '{ print $1 }' roster) expired; do
    e="enclaves/$name"
    [[ -d "$e" ]] || continue
    cp "$docs_ca/ca.pem" "$e/permissions_ca.cert.pem"
    sign governance.xml "$docs_ca" "$e/governance.p7s"
    sign permissions.xml "$docs_ca" "$e/permissions.p7s"
  done
}

if [[ "$mode" == create ]]; then
  make_ca ca funnelfc-ca
  for name in vehicle ground observer; do
    make_identity "enclaves/$name" ca "funnelfc-$name" "$days"
    echo "$name $name $not_before $not_after" >> roster
  done
  make_identity enclaves/expired ca funnelfc-expired -1
  printf 'namespace %s\ndomain %s\n' "$ns" "$domain" > settings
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
$(topic_rule "*" SIGN)
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  roster_permissions
  sign_documents
  # The stranger: an identity, a CA and documents of its own, everything on this namespace allowed to itself
  # (what a stranger would grant itself).
  make_ca stranger_ca funnelfc-stranger-ca
  make_identity enclaves/stranger stranger_ca funnelfc-stranger "$days"
  permissions_document "$(grant stranger "$(subject enclaves/stranger/cert.pem)" "$telemetry $status $cmd" \
    "$telemetry $status $cmd" "$not_before" "$not_after")" > stranger_permissions.xml
  cp stranger_ca/ca.pem enclaves/stranger/permissions_ca.cert.pem
  sign governance.xml stranger_ca enclaves/stranger/governance.p7s
  sign stranger_permissions.xml stranger_ca enclaves/stranger/permissions.p7s
  rm -rf stranger_ca stranger_permissions.xml
  done_line="enclaves vehicle ground observer expired stranger; governance and permissions for rt/$ns/*, domain $domain"
elif [[ -n "$enrol" ]]; then
  make_identity "enclaves/$enrol" ca "funnelfc-$enrol" "$days"
  echo "$enrol $role $not_before $not_after" >> roster
  roster_permissions
  sign_documents
  done_line="enrolled $enrol ($role, CN=funnelfc-$enrol, until $not_after); permissions signed anew in every enclave"
else
  awk -v name="$revoke" '$1 != name' roster > roster.new
  mv roster.new roster
  mkdir -p revoked
  rm -rf "revoked/$revoke"
  mv "enclaves/$revoke" "revoked/$revoke"
  rm -rf permissions_ca
  make_ca permissions_ca funnelfc-documents-ca  # a new key: documents signed by the old one are refused
  roster_permissions
  sign_documents
  done_line="revoked $revoke (its enclave moved to revoked/$revoke); documents signed by a new CA in permissions_ca/"
  done_line+=", given to every remaining enclave"
fi
chmod 600 ca/ca.key enclaves/*/key.pem
[[ ! -d permissions_ca ]] || chmod 600 permissions_ca/ca.key

cd - > /dev/null
if [[ "$mode" == create ]]; then
  mv "$work" "$out"
else
  rm -rf "$out.old"
  mv "$out" "$out.old"
  mv "$work" "$out"
  rm -rf "$out.old"
fi
trap - EXIT
echo "dds_security_setup: $out ($done_line)"
