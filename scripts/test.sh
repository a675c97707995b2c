#!/usr/bin/env bash
# The whole test suite: formatting, lints, every Rust test (and, once the wheel
# exists, the Python tests on the installed wheel). CI runs exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."

# Toolchain components: present on this machine's image; add them only if missing.
for c in rustfmt clippy; do
  rustup component list --installed 2>/dev/null | grep -q "^$c" || rustup component add "$c"
done

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --workspace
if [ -f py/pyproject.toml ]; then
  echo "== python wheel + pytest"
  bash scripts/test_python.sh
fi
