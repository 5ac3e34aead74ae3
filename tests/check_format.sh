#!/usr/bin/env bash
# Fails when a tracked C++ source differs from what clang-format makes of it
# (.clang-format: Google style, 100 columns). CI (.ci/run) runs it before the
# tests. Formatting differs between clang-format releases, so the check is
# pinned to Debian 12's clang-format 14; fix a failure with
#   git ls-files '*.h' '*.cc' '*.cpp' | xargs clang-format -i
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
fmt="${CLANG_FORMAT:-clang-format}"
version="$("$fmt" --version)"
if [[ ! "$version" =~ version\ 14\. ]]; then
  echo "check_format: needs clang-format 14 (Debian 12), found: $version" >&2
  exit 2
fi
mapfile -t files < <(git ls-files '*.h' '*.cc' '*.cpp')
if ! "$fmt" --dry-run --Werror "${files[@]}" 2> /tmp/nsfg_format.$$; then
  grep -E '^[^ ].*: (error|warning):' /tmp/nsfg_format.$$ | cut -d: -f1 | sort -u |
    sed 's/^/check_format: not formatted: /' >&2
  rm -f /tmp/nsfg_format.$$
  exit 1
fi
rm -f /tmp/nsfg_format.$$
echo "check_format: ${#files[@]} files formatted"
