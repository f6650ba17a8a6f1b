#!/bin/sh
# sundials-source.sh DIR VERSION: unpacks Debian's source package sundials=VERSION into DIR/src.
#
# apt is given a deb-src entry for Debian 12's own archive privately, through its Dir::Etc and
# Dir::State options and a list folder of its own under DIR, so that the machine's apt
# configuration and its package lists are left as they were. apt checks the archive's signature
# against Debian's keyring and the files' hashes against the signed index; dpkg-source then
# applies Debian's patches. Nothing comes from anywhere but deb.debian.org.
set -eu
dir=$1
version=$2
apt="$dir/apt"
mkdir -p "$apt/sources.list.d" "$apt/lists/partial" "$dir/download"
keyring=/usr/share/keyrings/debian-archive-keyring.gpg
for suite in bookworm bookworm-updates; do
    echo "deb-src [signed-by=$keyring] http://deb.debian.org/debian $suite main"
done > "$apt/sources.list"
echo "deb-src [signed-by=$keyring] http://deb.debian.org/debian-security bookworm-security main" \
    >> "$apt/sources.list"
set -- -o "Dir::Etc::SourceList=$apt/sources.list" -o "Dir::Etc::SourceParts=$apt/sources.list.d" \
    -o "Dir::State::Lists=$apt/lists" -o "Debug::NoLocking=1" -o "APT::Sandbox::User=$(id -un)"
apt-get -q "$@" update
cd "$dir/download"
apt-get -q "$@" source --download-only "sundials=$version"
rm -rf "$dir/src"
dpkg-source --no-check -x sundials_*.dsc "$dir/src"
