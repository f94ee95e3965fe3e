"""The Rust core and the numpy reference are one discretisation: they agree to round-off."""

from __future__ import annotations

import numpy as np
import pytest
import vlfs
import vlfs.reference


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize(
    "scheme", [dict(scheme="newmark"), dict(scheme="generalized-alpha", rho_inf=0.6)]
)
def test_rust_matches_reference_on_random_30_dof_case_with_full_kernel(system30, scheme):
    s = system30
    rng = np.random.default_rng(7)
    D = rng.standard_normal((4, 30))
    E = rng.standard_normal((4, 30))
    args = (s.mass, s.stiffness, s.force, s.dt)
    kwargs = dict(
        kernel=s.kernel,
        damping=s.damping,
        x0=s.x0,
        v0=s.v0,
        output_displacement=D,
        output_velocity=E,
        **scheme,
    )
    fast = vlfs.solve_cummins(*args, **kwargs)
    slow = vlfs.reference.solve_cummins(*args, **kwargs)
    for name in ("displacement", "velocity", "acceleration", "output"):
        diff = relative_difference(getattr(fast, name), getattr(slow, name))
        assert diff <= 1e-10, f"{name}: relative difference {diff:.2e}"
    np.testing.assert_array_equal(fast.time, slow.time)
    # The kernel mattered: without it the answer is far from both.
    bare = vlfs.solve_cummins(*args, damping=s.damping, x0=s.x0, v0=s.v0, **scheme)
    assert relative_difference(bare.displacement, slow.displacement) > 1e-3


def test_output_only_run_keeps_no_states_and_gives_the_same_output(system30):
    s = system30
    D = np.eye(30)[:3]
    full = vlfs.solve_cummins(
        s.mass, s.stiffness, s.force, s.dt, kernel=s.kernel, output_displacement=D
    )
    lean = vlfs.solve_cummins(
        s.mass,
        s.stiffness,
        s.force,
        s.dt,
        kernel=s.kernel,
        output_displacement=D,
        store_states=False,
    )
    assert lean.displacement is None and lean.velocity is None and lean.acceleration is None
    np.testing.assert_array_equal(lean.output, full.output)
    np.testing.assert_array_equal(full.output, full.displacement[:, :3])


def test_same_inputs_give_bitwise_identical_results(system30):
    s = system30
    runs = [
        vlfs.solve_cummins(s.mass, s.stiffness, s.force, s.dt, kernel=s.kernel, v0=s.v0)
        for _ in range(2)
    ]
    assert runs[0].displacement.tobytes() == runs[1].displacement.tobytes()


@pytest.mark.parametrize("memory_block", [None, 1, 16])
def test_every_memory_evaluation_matches_the_reference_on_a_long_memory(
    system12_long_memory, memory_block
):
    # 600 lags: the automatic evaluation (None) sums the far lags by partitioned FFT.
    s = system12_long_memory
    args = (s.mass, s.stiffness, s.force, s.dt)
    kwargs = dict(kernel=s.kernel, damping=s.damping, x0=s.x0, v0=s.v0)
    fast = vlfs.solve_cummins(*args, memory_block=memory_block, **kwargs)
    slow = vlfs.reference.solve_cummins(*args, **kwargs)
    for name in ("displacement", "velocity", "acceleration"):
        diff = relative_difference(getattr(fast, name), getattr(slow, name))
        assert diff <= 1e-10, f"{name}: relative difference {diff:.2e}"


@pytest.mark.parametrize("memory_block", [0, -1, 1.5, True])
def test_a_bad_memory_block_is_named(system30, memory_block):
    s = system30
    with pytest.raises(vlfs.InputError, match="memory_block"):
        vlfs.solve_cummins(s.mass, s.stiffness, s.force, s.dt, memory_block=memory_block)


def test_rk4_matches_the_reference_and_refuses_a_step_above_its_limit(system30):
    # WEC-Sim's explicit scheme (memory held over a step) on the random case at a
    # tenth of its step, from a nonzero start; with a 1e6 times stiffer system
    # the step is too long for it.
    s = system30
    dt = s.dt / 10
    force = s.force[:300]
    midpoint = 0.5 * (force[1:] + force[:-1])
    args = (s.mass, s.stiffness, force, dt)
    kwargs = dict(
        kernel=s.kernel[::10].copy(),
        damping=s.damping,
        x0=s.x0,
        v0=s.v0,
        scheme="rk4",
        force_midpoint=midpoint,
    )
    fast = vlfs.solve_cummins(*args, **kwargs)
    slow = vlfs.reference.solve_cummins(*args, **kwargs)
    for name in ("displacement", "velocity", "acceleration"):
        diff = relative_difference(getattr(fast, name), getattr(slow, name))
        assert diff <= 1e-10, f"{name}: relative difference {diff:.2e}"
    newmark = vlfs.solve_cummins(*args, **{**kwargs, "scheme": "newmark", "force_midpoint": None})
    assert relative_difference(newmark.displacement, slow.displacement) > 1e-6
    with pytest.raises(vlfs.InputError, match="stability limit of the explicit rk4 scheme"):
        vlfs.solve_cummins(s.mass, 1e6 * s.stiffness, force, dt, **kwargs)
    with pytest.raises(vlfs.InputError, match="force_midpoint"):
        vlfs.solve_cummins(*args, **{**kwargs, "force_midpoint": None})
