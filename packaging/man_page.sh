#!/usr/bin/env bash
# Writes a man page for PROGRAM from its own --help and --version (help2man), with a COMMANDS
# section of each subcommand's --help when --subcommands is given (the subcommands are those
# its --help lists under SUBCOMMANDS).
#   man_page.sh HELP2MAN PROGRAM OUT.1.gz "one-line description" [--subcommands]
set -euo pipefail
help2man=$1 program=$2 out=$3 name=$4
shift 4
include=$(mktemp)
# Run it by its bare name, so its help says "Usage: icocal …", not the build path.
bin=$(mktemp -d)
trap 'rm -rf "$include" "$include.1" "$bin"' EXIT
ln -s "$(realpath "$program")" "$bin/$(basename "$program")"
export PATH="$bin:$PATH"
program=$(basename "$program")
if [ "${1:-}" = --subcommands ]; then
  subcommands=$("$program" --help | sed -n '/^SUBCOMMANDS:/I,$p' | awk 'NR > 1 && NF { print $1 }')
  [ -n "$subcommands" ] || { echo "man_page.sh: $program --help lists no subcommands" >&2; exit 1; }
  echo "[COMMANDS]" >"$include"
  for sub in $subcommands; do
    printf '.SS %s\n.nf\n' "$sub" >>"$include"
    # Each subcommand's help as written (roff-escaped backslashes and leading dots).
    "$program" "$sub" --help | sed -e 's/\\/\\e/g' -e 's/^\./\\\&./' >>"$include"
    printf '.fi\n' >>"$include"
  done
fi
# The programs run headless here: no display, no settings written.
extra=()
[ -s "$include" ] && extra=(--include="$include")
env -u DISPLAY -u WAYLAND_DISPLAY "$help2man" --no-info --no-discard-stderr --name="$name" \
  "${extra[@]}" --output="$include.1" "$program"
gzip -9n <"$include.1" >"$out.tmp"  # as Debian ships man pages
mv "$out.tmp" "$out"
