#!/usr/bin/env bash
# The layering of the sources (docs/architecture.md, "Folders as built"), checked on the project's
# own #include lines:
#   1. lang/ includes nothing of ours outside lang/ (it depends on no other module);
#   2. solver/ never includes lang/ or runtime/;
#   3. a header in an internal/ folder is included only from its own module (lang, runtime, or
#      solver/NAME), its tests and its benchmarks.
# Prints each violation as FILE:LINE: the include and the rule, and exits 1 when there is one.
set -euo pipefail
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
cd "$root"

# The module of a path, in $module: lang/parser/x.cpp -> lang; solver/cable/y.hpp -> solver/cable.
module_of() {
  local first="${1%%/*}" rest="${1#*/}"
  if [ "$first" = solver ]; then module="solver/${rest%%/*}"; else module="$first"; fi
}

violations=0
while IFS= read -r line; do
  file="${line%%:*}"
  rest="${line#*:}"
  lineno="${rest%%:*}"
  [[ "$rest" =~ \#[[:space:]]*include[[:space:]]*\"([^\"]*)\" ]] || continue
  included="${BASH_REMATCH[1]}"
  case "$included" in lang/* | solver/* | runtime/* | tests/* | bench/*) ;; *) continue ;; esac
  module_of "$file"
  from="$module"
  module_of "$included"
  to="$module"
  rule=""
  if [ "$from" = lang ] && [ "$to" != lang ]; then
    rule="lang/ includes only lang/"
  elif [[ "$file" == solver/* ]] && [[ "$included" == lang/* || "$included" == runtime/* ]]; then
    rule="solver/ never includes lang/ or runtime/"
  elif [[ "$included" == */internal/* ]] && [ "$from" != "$to" ] && [[ "$file" != tests/* ]] &&
    [[ "$file" != bench/* ]] && [[ "$file" != fuzz/* ]]; then
    rule="a header in internal/ is private to $to"
  fi
  if [ -n "$rule" ]; then
    echo "$file:$lineno: #include \"$included\": $rule"
    violations=$((violations + 1))
  fi
done < <(git ls-files -- '*.cpp' '*.hpp' | xargs grep -n '^[[:space:]]*#[[:space:]]*include "' /dev/null)

if [ "$violations" -gt 0 ]; then
  echo "check_layering: $violations violation(s)"
  exit 1
fi
echo "check_layering: the includes keep the layering"
