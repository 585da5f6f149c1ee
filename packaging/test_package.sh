#!/usr/bin/env bash
# ctest package.deb: the Debian package as a user gets it. Builds it from the release build
# (cmake --build BUILD --target package), checks its control data and contents with dpkg-deb,
# installs it, runs the installed `icocal design --json` and `python3 -c "import icocal"` from
# outside the build and source trees, purges it and checks that nothing of it is left.
#   test_package.sh CMAKE BUILD_DIR VERSION
set -euo pipefail
cmake=$1 build=$2 version=$3
fail() { echo "package test: FAIL: $*" >&2; exit 1; }

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo -n true 2>/dev/null || fail "installing the package needs root or password-less sudo"
  sudo_cmd=(sudo -n)
fi
# One package test at a time on a machine (several checkouts may run their suites at once).
exec 9>/tmp/icocal-package-test.lock
flock 9
if dpkg-query -W -f='${Status}' icocal 2>/dev/null | grep -q "install ok installed"; then
  fail "a package icocal is installed already; this test installs and removes its own, so" \
       "remove that one first (sudo apt remove icocal)"
fi

"$cmake" --build "$build" --target package >"$build/package.log" 2>&1 ||
  { tail -30 "$build/package.log" >&2; fail "cmake --build $build --target package"; }
deb="$build/icocal_${version}_$(dpkg --print-architecture).deb"
[ -f "$deb" ] || fail "no $deb after the package target"

# Control data: name, version, computed library dependencies, the maintainer scripts.
info=$(dpkg-deb --info "$deb")
field() { dpkg-deb --field "$deb" "$1"; }
[ "$(field Package)" = icocal ] || fail "Package is '$(field Package)'"
[ "$(field Version)" = "$version" ] || fail "Version is '$(field Version)', not $version"
depends=$(field Depends)
for dep in libc6 libstdc++6 libzip4 python3-numpy; do
  grep -q "\b$dep\b" <<<"$depends" || fail "Depends lacks $dep (shlibdeps?): $depends"
done
for script in postinst prerm postrm; do
  grep -q "^ *[0-9]* bytes, *[0-9]* lines *\* *$script" <<<"$info" ||
    fail "no executable $script in the control archive: $info"
done

# Contents: both programs, man pages, profiles, udev rule, desktop entry, icon, module.
contents=$(dpkg-deb --contents "$deb" | awk '{ print $NF }' | sed 's|^\./|/|')
expect() { grep -qx -- "$1" <<<"$contents" || fail "the package has no $1"; }
expect /usr/bin/icocal
expect /usr/share/man/man1/icocal.1.gz
expect /usr/lib/udev/rules.d/70-icocal.rules
expect /usr/lib/python3/dist-packages/icocal/__init__.py
grep -qx '/usr/lib/python3/dist-packages/icocal/_native\.cpython-.*\.so' <<<"$contents" ||
  fail "the package has no compiled module icocal/_native"
grep -q '^/usr/share/icocal/profiles/.*\.json$' <<<"$contents" || fail "no device profiles"
if [ -x "$build/app/icocal-app" ]; then
  expect /usr/bin/icocal-app
  expect /usr/share/man/man1/icocal-app.1.gz
  expect /usr/share/applications/icocal.desktop
  expect /usr/share/icons/hicolor/scalable/apps/icocal.svg
fi
if grep -q -e "^$build" -e '/build/' -e '/work/' <<<"$contents"; then
  fail "build paths in the package"
fi

installed=0 away=""
cleanup() {
  [ -n "$away" ] && rm -rf "$away"
  [ "$installed" = 1 ] && "${sudo_cmd[@]}" dpkg --purge icocal >/dev/null 2>&1 || true
}
trap cleanup EXIT
"${sudo_cmd[@]}" dpkg -i "$deb" || fail "dpkg -i $deb"
installed=1

# The installed programs and module, from an empty directory with a plain environment.
away=$(mktemp -d)
run() { (cd "$away" && env -i PATH=/usr/bin:/bin HOME="$away" LANG=C.UTF-8 "$@"); }
[ "$(run sh -c "command -v icocal")" = /usr/bin/icocal ] || fail "icocal is not /usr/bin/icocal"
run icocal --version | grep -q "$version" || fail "icocal --version does not say $version"
design=$(run icocal design --json) || fail "the installed icocal design --json"
run /usr/bin/python3 -c '
import json, sys
import icocal
assert icocal.__file__.startswith("/usr/lib/python3/dist-packages/icocal/"), icocal.__file__
assert icocal.__version__ == sys.argv[1], icocal.__version__
assert icocal.design() == json.loads(sys.argv[2]), "the module and the CLI disagree"
assert abs(icocal.design()["d_efficiency"] - 1) < 1e-9
' "$version" "$design" || fail "python3 -c 'import icocal' with the installed module"
run man -w icocal >/dev/null 2>&1 || ! command -v man >/dev/null || fail "man icocal"
rmdir "$away" && away=""

# Purge, and nothing of the package is left (its bytecode included, which import wrote).
"${sudo_cmd[@]}" dpkg --purge icocal || fail "dpkg --purge icocal"
installed=0
dpkg-query -W -f='${Status}' icocal 2>/dev/null | grep -q "install ok installed" &&
  fail "icocal still installed after the purge"
left=()
while read -r f; do
  [ -z "$f" ] || [ "$f" = / ] && continue
  case "$f" in */) continue ;; esac
  [ -e "$f" ] && [ ! -d "$f" ] && left+=("$f")
done <<<"$contents"
for d in /usr/share/icocal /usr/lib/python3/dist-packages/icocal; do
  [ -e "$d" ] && left+=("$d")
done
[ ${#left[@]} -eq 0 ] || fail "left behind after the purge: ${left[*]}"
echo "package test: $(basename "$deb") ($(du -k "$deb" | cut -f1) kB) built, checked, installed," \
     "run and purged"
