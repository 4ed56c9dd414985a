#!/usr/bin/env bash
# Build ONE abi3 wheel (PyO3 abi3-py310, tag cp310-abi3) with maturin, then, for each CPython >= 3.10
# found on this machine, install it into a fresh venv and import it with no Rust toolchain on PATH.
#
# Interpreters: python3.N on PATH, /usr/bin, /usr/local/bin and $PYENV_ROOT/versions/*/bin (pyenv's
# own builds, not its shims), deduplicated by real path; set WHEEL_CHECK_PYTHONS="p1 p2 …" to choose.
# The build interpreter (for maturin only) is $WHEEL_CHECK_BUILD_PYTHON, default python3.
# Fails (non-zero) if the wheel is not a single cp310-abi3 wheel, if no interpreter qualifies, or if
# any interpreter fails to install, import, trim the flap blade to convergence, or run `rotortrim --version`.
set -euo pipefail
cd "$(dirname "$0")/.."
export PIP_DISABLE_PIP_VERSION_CHECK=1 MPLBACKEND=Agg

fail() { echo "wheel check FAILED: $*" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/wheel-check.XXXXXX")
trap 'rm -rf "$work"' EXIT

# ---- build the one wheel (maturin from PyPI, in its own venv)
build_py=${WHEEL_CHECK_BUILD_PYTHON:-python3}
echo "-- build: maturin build --release (build interpreter: $("$build_py" -c 'import sys; print(sys.executable, sys.version.split()[0])'))"
"$build_py" -m venv "$work/build"
"$work/build/bin/pip" install -q "maturin>=1.7,<2"
"$work/build/bin/maturin" build --release --interpreter "$work/build/bin/python" --out "$work/dist"
shopt -s nullglob
wheels=("$work"/dist/*.whl)
shopt -u nullglob
[ "${#wheels[@]}" -eq 1 ] || fail "expected one wheel in $work/dist, found ${#wheels[@]}"
wheel=${wheels[0]}
name=$(basename "$wheel")
echo "wheel: $name"
case "$name" in
  rotortrim-*-cp310-abi3-*.whl) ;;
  *) fail "$name is not tagged cp310-abi3 (is pyo3's abi3-py310 feature on in crates/rotortrim_py/Cargo.toml?)" ;;
esac
# the compiled module inside must be the limited-API one, and the only one
sos=$("$work/build/bin/python" -c '
import sys, zipfile
print(" ".join(n for n in zipfile.ZipFile(sys.argv[1]).namelist() if n.endswith((".so", ".pyd"))))' "$wheel")
[ "$sos" = "rotortrim/_core.abi3.so" ] || fail "extension modules in the wheel: '$sos' (want rotortrim/_core.abi3.so only)"
echo "extension module: $sos"

# ---- the interpreters
candidates=()
if [ -n "${WHEEL_CHECK_PYTHONS:-}" ]; then
  read -r -a candidates <<<"$WHEEL_CHECK_PYTHONS"
else
  IFS=: read -r -a pathdirs <<<"$PATH"
  for d in "${pathdirs[@]}" /usr/bin /usr/local/bin "${PYENV_ROOT:-$HOME/.pyenv}"/versions/*/bin; do
    case "$d" in */.pyenv/shims|*/pyenv/shims) continue ;; esac
    for p in "$d"/python3.*; do
      [[ "$(basename "$p")" =~ ^python3\.[0-9]+$ ]] && [ -x "$p" ] && candidates+=("$p")
    done
  done
fi
pythons=()
declare -A seen=()
for p in "${candidates[@]}"; do
  info=$("$p" -c 'import os, sys; print(sys.implementation.name, sys.version_info[0], sys.version_info[1], os.path.realpath(sys.executable))' 2>/dev/null) || continue
  read -r impl major minor real <<<"$info"
  [ -z "${seen[$real]:-}" ] || continue
  seen[$real]=1
  if [ "$impl" != cpython ] || [ "$major" -ne 3 ] || [ "$minor" -lt 10 ]; then
    echo "skip: $p ($impl $major.$minor: not CPython >= 3.10)"
    continue
  fi
  pythons+=("$real")
done
[ "${#pythons[@]}" -gt 0 ] || fail "no CPython >= 3.10 found"
echo "interpreters: ${pythons[*]}"

# ---- one fresh venv each, with no Rust toolchain on PATH; every interpreter is checked, then any failure fails
check_one() {  # $1 interpreter, $2 venv directory; runs in a subshell under set -e
  local py=$1 venv=$2 ver tool where converged version
  local clean=(env -u CARGO_HOME -u RUSTUP_HOME -u RUSTUP_TOOLCHAIN -u CARGO -u RUSTC -u CARGO_TARGET_DIR
               -u PYTHONPATH -u PYTHONHOME -u VIRTUAL_ENV "PATH=$venv/bin:/usr/bin:/bin")
  ver=$("$py" -c 'import sys; print(sys.version.split()[0])')
  echo "-- CPython $ver ($py)"
  "${clean[@]}" "$py" -m venv "$venv"
  if tool=$("${clean[@]}" sh -c 'which cargo || which rustc || which rustup'); then
    fail "a Rust tool is on the clean PATH: $tool"
  fi
  echo "which cargo/rustc/rustup: none on PATH=$venv/bin:/usr/bin:/bin"
  cd "$work"  # outside the source tree, so the installed package is the one imported
  # binaries only: nothing may be compiled during the install
  "${clean[@]}" pip install -q --only-binary=:all: "$wheel"
  where=$("${clean[@]}" python -c '
import sys, rotortrim, rotortrim._core as core
assert rotortrim.__file__.startswith(sys.prefix), rotortrim.__file__
assert core.__file__.endswith("_core.abi3.so"), core.__file__
print(sys.executable, core.__file__)')
  echo "imported: $where"
  converged=$("${clean[@]}" python -c "import rotortrim; print(rotortrim.trim(rotortrim.models.flap()).converged)")
  echo "rotortrim.trim(rotortrim.models.flap()).converged: $converged"
  [ "$converged" = True ] || fail "CPython $ver: flap trim did not converge ($converged)"
  version=$("${clean[@]}" rotortrim --version)
  echo "rotortrim --version: $version"
  [[ "$version" =~ ^rotortrim\ [0-9] ]] || fail "CPython $ver: unexpected --version output '$version'"
}

passed=()
failed=()
i=0
for py in "${pythons[@]}"; do
  i=$((i + 1))
  set +e
  (set -e; check_one "$py" "$work/venv$i")
  rc=$?
  set -e
  ver=$("$py" -c 'import sys; print(sys.version.split()[0])')
  if [ "$rc" -eq 0 ]; then passed+=("CPython $ver ($py)"); else failed+=("CPython $ver ($py): exit $rc"); fi
done

echo "== wheel check: $name"
for r in "${passed[@]}"; do echo "   ok    $r"; done
for r in "${failed[@]+"${failed[@]}"}"; do echo "   FAIL  $r"; done
[ "${#failed[@]}" -eq 0 ] || fail "${#failed[@]} of ${#pythons[@]} interpreter(s) failed"
echo "== wheel check passed on ${#passed[@]} interpreter(s)"
