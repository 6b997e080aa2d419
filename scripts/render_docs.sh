#!/usr/bin/env bash
# Renders the documentation pictures from their sources kept beside them (Graphviz):
#   docs/architecture/architecture.dot → docs/architecture/architecture.svg
# Needs `dot` (Debian package graphviz, installed by scripts/setup.sh). Run it after editing a
# .dot file and commit both.
set -euo pipefail
cd "$(dirname "$0")/.."
for src in docs/architecture/*.dot; do
  dot -Tsvg "$src" -o "${src%.dot}.svg"
  echo "render_docs.sh: ${src%.dot}.svg"
done
