#!/usr/bin/env bash
# `make run`: imucald on one machine, in the foreground, with an admin key.
# Usage: deploy/run_local.sh BUILD_DIR DB LISTEN MAX_UPLOAD_MB ADMIN_KEY_FILE
# The key file is kept while it names a live admin key of DB, else made anew.
# The URL printed is the one imucald reports once it listens (LISTEN may give
# port 0: the kernel then picks one).
set -euo pipefail
build=$1 db=$2 listen=$3 max_upload_mb=$4 key_file=$5
imucald="$build/server/imucald"
imucal="$build/cli/imucal"

case "$db" in postgresql://*|postgres://*) ;; *) mkdir -p "$(dirname "$db")" ;; esac
mkdir -p "$(dirname "$key_file")"
key_id() { sed -n 's/^imk_\([^_]*\)_.*/\1/p' "$key_file"; }
key_is_live() {
  [ -s "$key_file" ] || return 1
  local id
  id=$(key_id)
  [ -n "$id" ] && "$imucald" keys list --db "$db" 2>/dev/null | awk -v id="$id" \
    '$1 == id && $2 == "admin" && $4 == "-" { found = 1 } END { exit !found }'
}
if ! key_is_live; then
  (umask 077 && "$imucald" keys add --db "$db" --scope admin --name "make run" >"$key_file.new" 2>/dev/null)
  mv "$key_file.new" "$key_file"
fi

# imucald's log lines go to stderr as they are; the line that says where it
# serves is followed by the first steps, with that address.
first_steps() {
  local url=$1
  cat >&2 <<EOF

imucald serves $url (database $db; Ctrl-C stops it).
An admin key is in $key_file. Upload a simulated run from another shell:
  $imucal simulate --out var/demo --unit 1 --seed 1
  IMUCAL_KEY=\$(cat $key_file) $imucal upload --server $url var/demo/*.txt
  curl -H "Authorization: Bearer \$(cat $key_file)" $url/v1/devices/SIM00001/calibration
The dashboard: $url/ (enter the key at the top of the page).

EOF
}
exec "$imucald" serve --db "$db" --listen "$listen" --max-upload-mb "$max_upload_mb" \
  2> >(while IFS= read -r line; do
         printf '%s\n' "$line" >&2
         if [[ $line == *'"message":"serving"'* && $line =~ \"address\":\"([^\"]*)\" ]]; then
           first_steps "${BASH_REMATCH[1]}"
         fi
       done)
