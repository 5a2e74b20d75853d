"""An analytic Couette region written against docs/protocol.md with the iceoryx2 Python package.

The steady plane Couette flow u(y) = u_b + (u_t - u_b)(y - y0)/(y1 - y0), v = 0, between the
mean tangential velocities u_b, u_t of its bottom and top sides (walls or coupled values), as
proto/examples/couette_region.rs; every sample is that profile (region units).

    python3 couette_region.py --case CASE --region NAME --run-id ID [--out DIR] [--set K=V]...

Needs Python >= 3.11 (tomllib) and `pip install iceoryx2==0.10.0`. Section numbers (§) refer to
docs/protocol.md.
"""

import argparse
import ctypes
import os
import sys
import time
import tomllib

try:
    import iceoryx2 as iox2
except ImportError as e:  # exit 2: nothing opened yet (§1)
    print(f"error: the iceoryx2 Python package is not importable ({e}); "
          "install it with `pip install iceoryx2==0.10.0`", file=sys.stderr)
    sys.exit(2)

u32, u64, f64 = ctypes.c_uint32, ctypes.c_uint64, ctypes.c_double


def wire(name, fields):
    """A #[repr(C)] payload type of §3 with its iceoryx2 type name."""
    return type(name, (ctypes.Structure,), {
        "_fields_": fields, "type_name": classmethod(lambda cls: name)})


Command = wire("td_Command_v1", [("kind", u32), ("flags", u32), ("seq", u64),
                                 ("iteration", u64), ("steps", u64), ("tau", f64)])
BcHeader = wire("td_BcHeader_v1", [
    ("run", u64), ("iteration", u64), ("region", u32), ("kind", u32), ("index", u32),
    ("len", u32), ("length_unit", f64), ("velocity_unit", f64)])
PointValue = wire("td_PointValue_v1", [("x", f64), ("y", f64), ("u", f64), ("v", f64)])
SampleHeader = wire("td_SampleHeader_v1", [
    ("run", u64), ("seq", u64), ("iteration", u64), ("set", u32), ("len", u32),
    ("time", f64), ("window_steps", u64)])
SampleRecord = wire("td_SampleRecord_v1", [
    (n, f64) for n in ("x", "y", "u", "v", "var_u", "var_v", "count", "density")])
# a continuum region sends no health: the record stays zero (flags = 0, verdict "unknown")
Health = wire("td_Health_v2", [("flags", u32), ("blocks", u32)] + [
    (n, f64) for n in ("temperature", "dof", "temperature_target", "energy_drift",
                       "density_mean", "density_max", "density_min")] + [
    (n, u64) for n in ("density_steps", "inserted", "deleted", "initial_particles",
                       "nonfinite", "failed_insertions")])
Status = wire("td_Status_v4", [
    ("kind", u32), ("text_len", u32), ("solver", u32), ("pad", u32), ("seq", u64),
    ("steps", u64), ("particles", u64), ("compute_s", f64), ("flux_correction", f64),
    ("text", ctypes.c_uint8 * 240), ("health", Health)])
for t, size in [(Command, 40), (BcHeader, 48), (PointValue, 32), (SampleHeader, 48),
                (SampleRecord, 64), (Health, 112), (Status, 408)]:
    assert ctypes.sizeof(t) == size and ctypes.alignment(t) == 8, t.type_name()

ADVANCE, SAMPLE, FINISH, SHUTDOWN, CHECKPOINT, RESTORE = 1, 2, 3, 4, 5, 6
READY, DONE, HEARTBEAT, ERROR, FINISHED = 1, 2, 3, 4, 5
VALUES, PROBES, STRESS = 0, 1, 2
FLAG_ACCUMULATE, SOLVER_NS, HEARTBEAT_S = 1, 1, 0.4


class Fail(Exception):
    """A failure after the channels are open: published as an `Error` status, exit 1."""


class Orphaned(Exception):
    """The coupler (the parent process) is gone: exit 3."""


def fnv1a(text):
    """The run hash of §3."""
    h = 0xCBF29CE484222325
    for b in text.encode():
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def load_case(path, sets):
    """The case TOML with the `--set KEY=VALUE` overrides of §1 applied."""
    with open(path, "rb") as f:
        case = tomllib.load(f)
    for s in sets:
        key, eq, text = s.partition("=")
        if not eq:
            raise ValueError(f"--set {s}: expected KEY=VALUE")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        parts, node, i = key.strip().split("."), case, 0
        while i < len(parts) - 1:  # every table on the path must exist; the last key may be new
            nxt = node.get(parts[i]) if isinstance(node, dict) else None
            if nxt is None:
                raise ValueError(f"--set {s}: no key `{'.'.join(parts[:i + 1])}` in the case")
            if isinstance(nxt, list):  # an array of tables: the element named by the next part
                hit = [e for e in nxt if isinstance(e, dict) and e.get("name") == parts[i + 1]]
                if i + 1 >= len(parts) - 1 or not hit:
                    raise ValueError(f"--set {s}: no {parts[i]} named `{parts[i + 1]}`")
                node, i = hit[0], i + 2
            else:
                node, i = nxt, i + 1
        if not isinstance(node, dict):
            raise ValueError(f"--set {s}: `{'.'.join(parts[:-1])}` is not a table")
        node[parts[-1]] = value
    return case


class Couette:
    """The region (region units): y extent, bottom and top velocity, probe sets."""

    def __init__(self, case, name):
        regions = case.get("region", [])
        idx = [i for i, r in enumerate(regions) if r.get("name") == name]
        if not idx:
            have = ", ".join(str(r.get("name")) for r in regions)
            raise ValueError(f"no [[region]] of that name in the case (regions: {have})")
        self.index, self.regions = idx[0], len(regions)
        r = regions[self.index]
        one = {"length": 1.0, "nu": 1.0}  # each key defaults to 1, also in [region.units]
        cu = {**one, **case.get("units", {})}
        ru = {**one, **r["units"]} if "units" in r else cu
        self.length = ru["length"] / cu["length"]  # §4, Eq. (13)
        velocity = (cu["length"] / ru["length"]) * (ru["nu"] / cu["nu"])
        self.dt = float(r["dt"])
        self.y = [float(v) * self.length for v in r["y"]]

        def side_u(b):
            return b.get("velocity", [0.0, 0.0])[0] * velocity if b.get("kind") == "wall" else 0.0

        self.wall = [side_u(r.get("bottom", {})), side_u(r.get("top", {}))]
        self.time, self.steps, self.probes = 0.0, 0, {}

    def sample(self, pts):
        (y0, y1), (ub, ut) = self.y, self.wall
        return [(x, y, ub + (ut - ub) * (y - y0) / (y1 - y0)) for x, y in pts]


class Link:
    """The solver's ends of the services of §2."""

    def __init__(self, run_id, region, regions):
        cfg = iox2.config.default()
        cfg.global_cfg.prefix = iox2.FileName.new(f"td_{run_id}_")
        self.node = (iox2.NodeBuilder.new().name(iox2.NodeName.new(f"td-{region}")).config(cfg)
                     .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                     .create(iox2.ServiceType.Ipc))

        def pubsub(channel, payload, header=None):
            b = (self.node.service_builder(iox2.ServiceName.new(f"td/{run_id}/{region}/{channel}"))
                 .publish_subscribe(payload))
            if header is not None:
                b = b.user_header(header)
            return (b.max_publishers(1).max_subscribers(1).max_nodes(2).history_size(0)
                    .subscriber_max_buffer_size(256).subscriber_max_borrowed_samples(4)
                    .enable_safe_overflow(False).open_or_create())

        def event(name, notifiers, nodes):
            return (self.node.service_builder(iox2.ServiceName.new(name)).event()
                    .max_notifiers(notifiers).max_listeners(1).max_nodes(nodes).open_or_create())

        def publisher(service, loans, slice_len=None):
            b = (service.publisher_builder().max_loaned_samples(loans)
                 .backpressure_strategy(iox2.BackpressureStrategy.RetryUntilDelivered))
            if slice_len is not None:
                b = (b.initial_max_slice_len(slice_len)
                     .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo))
            return b.create()

        self.cmd = pubsub("cmd", Command).subscriber_builder().buffer_size(256).create()
        self.bc = (pubsub("bc", iox2.Slice[PointValue], BcHeader)
                   .subscriber_builder().buffer_size(256).create())
        self.samples = publisher(pubsub("samples", iox2.Slice[SampleRecord], SampleHeader), 4, 1024)
        self.status = publisher(pubsub("status", Status), 2)
        self.wake = event(f"td/{run_id}/{region}/wake", 1, 2).listener_builder().create()
        self.coupler = (event(f"td/{run_id}/coupler/wake", regions, regions + 1)
                        .notifier_builder().create())


def validate(argv):
    """`validate --case F --region R [--set K=V]...`: exit 0, or 2 naming file, key, reason."""
    ap = argparse.ArgumentParser(prog="couette_region.py validate")
    for a in ("--case", "--region"):
        ap.add_argument(a, required=True)
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args(argv)
    try:
        Couette(load_case(args.case, args.set), args.region)
    except (OSError, ValueError, KeyError, TypeError, tomllib.TOMLDecodeError) as e:
        print(f"error: {args.case}: region {args.region}: {e}", file=sys.stderr)
        return 2
    return 0


def main():
    if sys.argv[1:2] == ["validate"]:
        return validate(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for a in ("--case", "--region", "--run-id"):
        ap.add_argument(a, required=True)
    ap.add_argument("--out")
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args()  # exits with code 2 on bad arguments
    parent = os.getppid()  # first: a coupler that dies during set-up is noticed too
    try:
        model = Couette(load_case(args.case, args.set), args.region)
    except (OSError, ValueError, KeyError, TypeError, tomllib.TOMLDecodeError) as e:
        print(f"error: {args.case}: region {args.region}: {e}", file=sys.stderr)
        return 2
    run = fnv1a(args.run_id)
    try:
        link = Link(args.run_id, args.region, model.regions)
    except Exception as e:  # iceoryx2 errors: attributes or types that do not match, ...
        print(f"error: region {args.region}: cannot open channels: {e!r}", file=sys.stderr)
        return 1
    compute = 0.0

    def status(kind, seq=0, text=""):
        raw = text.encode()[:240].decode(errors="ignore").encode()  # cut on a char boundary
        s = Status(kind=kind, text_len=len(raw), solver=SOLVER_NS if kind == READY else 0,
                   seq=seq, steps=model.steps, compute_s=compute)
        ctypes.memmove(s.text, raw, len(raw))
        link.status.send_copy(s)
        link.coupler.notify()

    def drain_bc():
        while (smp := link.bc.receive()) is not None:
            # element count from the sample header: Slice.len() of iceoryx2 0.10.0 is the
            # byte length (eclipse-iceoryx/iceoryx2#1533)
            h, recs, n = smp.user_header().contents, smp.payload(), smp.header.number_of_elements
            pts = [(recs[i].x, recs[i].y, recs[i].u) for i in range(n)]
            h = BcHeader.from_buffer_copy(h)
            smp.delete()
            for field, ok in (("run", h.run == run), ("region", h.region == model.index),
                              ("len", h.len == len(pts)),
                              ("kind", h.kind in (VALUES, PROBES, STRESS)),
                              ("index", h.kind == PROBES or h.index < 4)):  # sides 0..3 (§4)
                if not ok:
                    raise Fail(f"protocol violation: bc message with field {field} = "
                               f"{getattr(h, field)} (kind {h.kind}, index {h.index})")
            if h.kind == STRESS:
                raise Fail(f"no zero-overlap interface support (Stress on side {h.index})")
            if h.kind == PROBES:
                model.probes[h.index] = [(x, y) for x, y, _ in pts]
            elif h.index in (2, 3) and pts:  # left and right: the profile does not depend on x
                mean = 0.0
                for p in pts:  # left to right, as the Rust example (sum() compensates ≥ 3.12)
                    mean += p[2]
                model.wall[h.index - 2] = mean / len(pts)

    def publish_samples(c):
        for sid in sorted(model.probes):
            vals = model.sample(model.probes[sid])
            out = link.samples.loan_slice_uninit(len(vals))
            hh = out.user_header().contents
            hh.run, hh.seq, hh.iteration, hh.set, hh.len = run, c.seq, c.iteration, sid, len(vals)
            hh.time, hh.window_steps = model.time, 0
            recs = out.payload()
            for i, (x, y, u) in enumerate(vals):
                recs[i] = SampleRecord(x=x, y=y, u=u)
            out.assume_init().send()

    def execute(c):
        nonlocal compute
        t0 = time.monotonic()
        if c.kind == ADVANCE:
            if abs(c.steps * model.dt - c.tau) > 1e-9 * max(abs(c.tau), 1.0):
                raise Fail(f"Advance: {c.steps} steps of dt {model.dt} != tau {c.tau}")
            beat = time.monotonic()
            for _ in range(c.steps):
                model.time += model.dt
                model.steps += 1
                if time.monotonic() - beat > HEARTBEAT_S / 2:
                    status(HEARTBEAT, c.seq)
                    beat = time.monotonic()
                    if os.getppid() != parent:
                        raise Orphaned()
        if c.kind in (ADVANCE, SAMPLE):
            publish_samples(c)
            compute += time.monotonic() - t0
            status(DONE, c.seq)
        elif c.kind == FINISH:
            status(FINISHED, c.seq)
            return 0
        elif c.kind == SHUTDOWN:
            return 0
        elif c.kind in (CHECKPOINT, RESTORE):
            raise Fail("this solver cannot checkpoint; run without --checkpoint-every")
        else:
            raise Fail(f"protocol violation: command with field kind = {c.kind}")
        return None

    try:
        status(READY, 0, "couette_region.py (analytic plane Couette, Python)")
        while True:
            try:
                link.wake.timed_wait(iox2.Duration.from_secs_f64(0.25))
            except iox2.ListenerWaitError as e:
                if e.args != ("InterruptSignal",):  # a wait cut short by a signal: a wake-up
                    raise
            if os.getppid() != parent:
                raise Orphaned()
            drain_bc()
            while (smp := link.cmd.receive()) is not None:
                c = Command.from_buffer_copy(smp.payload().contents)
                smp.delete()
                drain_bc()
                if (code := execute(c)) is not None:
                    return code
    except Orphaned:
        print(f"region {args.region}: the coupler went away, exiting", file=sys.stderr)
        return 3
    except Exception as e:  # Fail, or anything unexpected (as a Rust panic)
        text = f"region {args.region}: {e if isinstance(e, Fail) else repr(e)}"
        print(f"error: {text}", file=sys.stderr)
        try:
            status(ERROR, 0, text)
        except Exception as e2:  # the channels themselves failed: the exit code says it
            print(f"error: region {args.region}: cannot publish the Error status: {e2!r}",
                  file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
