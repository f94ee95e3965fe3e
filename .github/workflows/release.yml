# Wheels for every platform and the sdist, each installed and smoke-tested on its
# runner (tools/smoke.py, the same test tools/check_wheel.py runs locally), then
# published to PyPI on a version tag by trusted publishing.
name: release

on:
  push:
    tags: ["v*"]
  workflow_dispatch:

permissions:
  contents: read

jobs:
  linux:
    name: linux ${{ matrix.target }} ${{ matrix.libc }}
    runs-on: ${{ matrix.runner }}
    strategy:
      fail-fast: false
      matrix:
        include:
          - { runner: ubuntu-24.04, target: x86_64, libc: manylinux_2_28 }
          - { runner: ubuntu-24.04-arm, target: aarch64, libc: manylinux_2_28 }
          - { runner: ubuntu-24.04, target: x86_64, libc: musllinux_1_2 }
          - { runner: ubuntu-24.04-arm, target: aarch64, libc: musllinux_1_2 }
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: build
        uses: PyO3/maturin-action@v1
        with:
          target: ${{ matrix.target }}
          manylinux: ${{ matrix.libc }}
          args: --release --out dist --auditwheel check
      - name: smoke test (glibc)
        if: startsWith(matrix.libc, 'manylinux')
        run: |
          python -m venv smoke-venv
          smoke-venv/bin/python -m pip install dist/*.whl
          smoke-venv/bin/python tools/smoke.py smoke
      - name: smoke test (musl)
        if: startsWith(matrix.libc, 'musllinux')
        run: |
          docker run --rm -v "$PWD:/io" -w /io python:3.12-alpine sh -c \
            "apk add --no-cache hdf5 && python -m pip install dist/*.whl && python tools/smoke.py smoke"
      - uses: actions/upload-artifact@v4
        with:
          name: wheels-linux-${{ matrix.target }}-${{ matrix.libc }}
          path: dist

  macos:
    name: macos ${{ matrix.target }}
    runs-on: ${{ matrix.runner }}
    strategy:
      fail-fast: false
      matrix:
        include:
          - { runner: macos-14, target: aarch64 }
          - { runner: macos-13, target: x86_64 }
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: build
        uses: PyO3/maturin-action@v1
        with:
          target: ${{ matrix.target }}
          args: --release --out dist
      - name: smoke test
        run: |
          python -m venv smoke-venv
          smoke-venv/bin/python -m pip install dist/*.whl
          smoke-venv/bin/python tools/smoke.py smoke
      - uses: actions/upload-artifact@v4
        with:
          name: wheels-macos-${{ matrix.target }}
          path: dist

  windows:
    name: windows x86_64
    runs-on: windows-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: build
        uses: PyO3/maturin-action@v1
        with:
          target: x64
          args: --release --out dist
      - name: smoke test
        shell: bash
        run: |
          python -m venv smoke-venv
          smoke-venv/Scripts/python -m pip install dist/*.whl
          smoke-venv/Scripts/python tools/smoke.py smoke
      - uses: actions/upload-artifact@v4
        with:
          name: wheels-windows-x86_64
          path: dist

  sdist:
    name: sdist
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: build
        uses: PyO3/maturin-action@v1
        with:
          command: sdist
          args: --out dist
      - name: install from source and smoke test
        run: |
          python -m venv smoke-venv
          smoke-venv/bin/python -m pip install dist/*.tar.gz
          smoke-venv/bin/python tools/smoke.py smoke
      - uses: actions/upload-artifact@v4
        with:
          name: sdist
          path: dist

  publish:
    name: publish to PyPI
    if: startsWith(github.ref, 'refs/tags/v')
    needs: [linux, macos, windows, sdist]
    runs-on: ubuntu-24.04
    environment: pypi
    permissions:
      id-token: write
    steps:
      - uses: actions/download-artifact@v4
        with:
          path: dist
          merge-multiple: true
      - uses: pypa/gh-action-pypi-publish@release/v1
        with:
          packages-dir: dist
