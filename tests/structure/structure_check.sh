#!/usr/bin/env bash
# The size and repetition limits of the project's own code (everything outside tests/ and the
# build folders). Fails naming each file:line that breaks one:
#   - no function longer than 100 lines, counted from the first line of its definition to its
#     closing brace as universal-ctags reports them; the one exception is a function whose
#     comment block directly above it says it "stays whole" and why (a game step that mirrors
#     its reference's one function);
#   - no source file longer than 500 lines;
#   - no block of 10 or more repeated lines, within a file or across files (jscpd).
# Usage: structure_check.sh SOURCE_DIR JSCPD
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" structure_check
src="${1:?usage: structure_check.sh SOURCE_DIR JSCPD}"
jscpd="${2:?usage: structure_check.sh SOURCE_DIR JSCPD}"
max_function=100
max_file=500
min_clone=10
need ctags "universal-ctags (scripts/setup.sh installs it)"
[[ -x "$jscpd" ]] || fail "jscpd is missing (got '$jscpd'); scripts/setup.sh installs it"

cd "$src"
mapfile -t files < <(find . \( -path ./tests -o -path './build*' -o -path './.*' \) -prune -o \
  \( -name '*.cc' -o -name '*.h' \) -type f -print | sed 's|^\./||' | sort)
[[ ${#files[@]} -gt 0 ]] || fail "no .cc or .h file under $src"
problems=()

# long files
for f in "${files[@]}"; do
  n=$(wc -l < "$f")
  if ((n > max_file)); then problems+=("$f: $n lines (at most $max_file)"); fi
done

# long functions: name, file, first and last line of each definition
while IFS=$'\t' read -r name file first last; do
  lines=$((last - first + 1))
  ((lines > max_function)) || continue
  # the comment block directly above the definition
  above=$(awk -v first="$first" 'NR < first { if ($0 ~ /^[[:space:]]*\/\//) block = block "\n" $0; else block = "" }
                                  END { print block }' "$file")
  if grep -q "stays whole" <<< "$above"; then continue; fi
  problems+=("$file:$first: function $name has $lines lines (at most $max_function)")
done < <(ctags --languages=C++ --kinds-C++=f --fields=+ne -o - "${files[@]}" |
  awk -F'\t' '{ first = ""; last = ""
                for (i = 4; i <= NF; ++i) {
                  if ($i ~ /^line:/) first = substr($i, 6)
                  if ($i ~ /^end:/) last = substr($i, 5)
                }
                if (first != "" && last != "") print $1 "\t" $2 "\t" first "\t" last }')

# repeated blocks
if ! clones=$("$jscpd" --min-lines "$min_clone" --format cpp --reporters console --no-colors --absolute \
  --exit-code 1 "${files[@]}" 2>&1); then
  problems+=("repeated blocks of $min_clone or more lines (jscpd):" "$clones")
fi

if ((${#problems[@]} > 0)); then
  printf '%s\n' "${problems[@]}" >&2
  fail "${#problems[@]} problem(s) in ${#files[@]} files (limits: functions $max_function lines, files $max_file lines, no repeated block of $min_clone lines)"
fi
echo "structure_check: ${#files[@]} files: no function over $max_function lines, no file over $max_file lines, no repeated block of $min_clone lines"
