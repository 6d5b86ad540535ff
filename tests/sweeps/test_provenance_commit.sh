#!/usr/bin/env bash
# The commit a binary writes into every result (gdsweep --version, provenance/git_commit) is the
# source tree's present one: built from a clean checkout it is HEAD, with local changes HEAD-dirty.
# (It used to be read at configure time only, so a rebuild after a commit kept the older one.)
#   test_provenance_commit.sh GDSWEEP SOURCE_DIR
set -euo pipefail
bin="$1"; src="$2"
if ! head=$(git -C "$src" rev-parse --short=12 HEAD 2>/dev/null); then
  echo "not a git checkout: the binary says $("$bin" --version)"; exit 0
fi
[[ -n "$(git -C "$src" status --porcelain --untracked-files=no)" ]] && head="$head-dirty"
said=$("$bin" --version | sed -n 's/^gdsweep [^ ]* (\([^,]*\),.*/\1/p')
if [[ "$said" != "$head" ]]; then
  echo "FAIL: the binary says commit '$said', the source tree is at '$head' (rebuild, or the stamp is stale)"; exit 1
fi
echo "ok: $said"
