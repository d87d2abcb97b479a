#!/usr/bin/env bash
# Prints the path of a Python >= 3.12 (drake 1.58 needs it): first on PATH,
# then among pyenv's installed versions (oldest first: 3.12 is the tested
# one).  Exits 1 with a message if none.
set -u
works() {  # a candidate counts only if it runs and is new enough
  "$1" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 12) else 1)' \
    >/dev/null 2>&1
}
for name in python3.12 python3.13 python3.14 python3; do
  path=$(command -v "$name" 2>/dev/null) || continue
  if works "$path"; then echo "$path"; exit 0; fi
done
roots=()
if command -v pyenv >/dev/null 2>&1; then roots+=("$(pyenv root)"); fi
roots+=("${PYENV_ROOT:-$HOME/.pyenv}")
for root in "${roots[@]}"; do
  for path in $(ls -d "$root"/versions/3.*/bin/python3.* 2>/dev/null | sort -V); do
    [[ "$path" =~ python3\.[0-9]+$ ]] || continue
    if works "$path"; then echo "$path"; exit 0; fi
  done
done
echo "drake-ballbot needs Python >= 3.12 (drake 1.58 requires it) and found" \
     "none on PATH or under pyenv. Install one (e.g. 'pyenv install 3.12'" \
     "or your system's python3.12 package) and run make again." >&2
exit 1
