# Sourced by ./run and ./test: put a locked set (requirements/*.lock, tools/lock.py) into .venv.
# install_locked LOCK_FILE MODE: MODE "sync" makes .venv exactly the lock (./test), "install"
# adds the lock's pins and leaves other packages alone (./run, so it keeps ./test's extras).
install_locked() {
  local lock=$1 mode=$2 py=${PYTHON:-python3}
  if [ ! -x .venv/bin/python ]; then
    echo "==> creating .venv"
    "$py" -m venv .venv
  fi
  if [ ! -x .venv/bin/uv ]; then
    # The one pip step: the installer itself, pinned with its hashes.
    .venv/bin/python -m pip install -q --disable-pip-version-check --require-hashes --no-deps \
      -r "$(dirname "$lock")/uv.lock"
  fi
  if [ "$mode" = sync ]; then
    .venv/bin/uv pip sync -q --compile-bytecode --require-hashes --python .venv/bin/python "$lock"
  else
    .venv/bin/uv pip install -q --compile-bytecode --require-hashes --python .venv/bin/python -r "$lock"
  fi
  # The project itself, built with the locked setuptools (no build-isolation download).
  .venv/bin/uv pip install -q --python .venv/bin/python --no-deps --no-build-isolation -e .
}
