#!/usr/bin/env bash
# The README is the way in: every page of docs/ must be linked from it, and every docs/ link in
# it must lead to a page (the pages other branches add are listed in EXPECTED until they land).
set -euo pipefail
root=$1
readme=$root/README.md
fail=0
lines=$(wc -l <"$readme")
if (( lines > 200 )); then echo "README.md has $lines lines (at most 200)"; fail=1; fi
for page in "$root"/docs/*.md; do
  name=docs/$(basename "$page")
  grep -q "($name)" "$readme" || { echo "README.md does not link $name"; fail=1; }
done
EXPECTED=""
for link in $(grep -o '(docs/[^)#]*\.md' "$readme" | tr -d '(' | sort -u); do
  [[ -f $root/$link ]] && continue
  [[ " $EXPECTED " == *" $link "* ]] && { echo "note: $link is linked, not yet present"; continue; }
  echo "README.md links $link, which does not exist"; fail=1
done
exit $fail
