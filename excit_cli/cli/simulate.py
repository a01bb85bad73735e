"""``excit simulate`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

import typer

from excit_cli.cli import options as opt
from excit_cli.cli.console import ROBOT_SETTINGS, ConsoleEvents, err_console, reported, settled


def simulate(
    ctx: typer.Context,
    coefficients: opt.SimulateCoefficients,
    out: opt.LogOut,
    robot: opt.Robot = None,
    urdf: opt.UrdfAlone = None,
    drives: opt.Drives = None,
    rate: opt.Rate = 1000.0,
    periods: opt.Periods = 5,
    position_noise: opt.PositionNoise = 0.0,
    torque_noise: opt.TorqueNoise = 0.0,
    payload_mass: opt.PayloadMass = None,
    payload_com: opt.PayloadCom = None,
    payload_inertia: opt.PayloadInertia = None,
    payload_frame: opt.PayloadFrame = None,
    derivatives: opt.Derivatives = False,
    jitter: opt.Jitter = 0.0,
    position_quantum: opt.PositionQuantum = 0.0,
    gains: opt.Gains = None,
    load_friction: opt.SimLoadFriction = 0.0,
    lead_in: opt.LeadIn = 0.0,
    delay: opt.Delay = 0.0,
    single_pass: opt.SinglePass = False,
    damage_lines: opt.DamageLines = 0,
    velocity_noise: opt.VelocityNoise = 0.0,
    seed: opt.Seed = 0,
    config: opt.Config = None,
) -> None:
    """Write a synthetic robot log (RNEA + drives + noise) for a trajectory.

    The field-log options write what a real controller records (docs/files.md, "Field logs and
    single runs").
    """
    options = dict(locals())
    from excit_cli.commands.simulate import SimulateRequest, SimulationSettings, run_simulate
    from excit_cli.commands.simulate_field import FieldSettings

    with reported():
        got = settled(ctx, options, (*ROBOT_SETTINGS, "drives", "payload_frame"), coefficients)
        settings = SimulationSettings(
            rate=rate,
            periods=periods,
            position_noise=position_noise,
            torque_noise=torque_noise,
            seed=seed,
        )
        field_log = FieldSettings(
            jitter=jitter,
            position_quantum=position_quantum,
            gains=gains,
            load_friction=load_friction,
            lead_in=lead_in,
            delay=delay,
            single_pass=single_pass,
            damage_lines=damage_lines,
            velocity_noise=velocity_noise,
        )
        request = SimulateRequest(
            coefficients=coefficients,
            out=out,
            robot=got["robot"],
            urdf=got["urdf"],
            drives=got["drives"],
            settings=settings,
            payload_mass=payload_mass,
            payload_com=payload_com,
            payload_inertia=payload_inertia,
            payload_frame=got["payload_frame"],
            derivatives=derivatives,
            field_log=field_log,
        )
        outcome = run_simulate(request, ConsoleEvents())
    log = outcome.log
    err_console.print(
        f"wrote {out}: {len(log.t)} samples at {rate:g} Hz, {periods} periods; torque noise std "
        + ", ".join(f"{s:.3g}" for s in log.tau_noise_std)
        + f" [N m]; noise floor ||noise|| / ||tau|| = {outcome.noise_floor:.5f}",
        highlight=False,
        soft_wrap=True,
    )
