"""Interrupts on the controller model: edges, scope, priority, ENABLE/DISABLE (no motion)."""

from __future__ import annotations

from support.krl_runs import data, run_text

DAT = "DEFDAT PROG\n  DECL INT HITS=0\n  DECL INT ORDER=0\nENDDAT\n"
HANDLERS = (
    "DEF ON_A()\n  HITS=HITS+1\n  ORDER=ORDER*10+1\nEND\n"
    "DEF ON_B()\n  ORDER=ORDER*10+2\nEND\n"
    "DEF SLOW()\n  ORDER=ORDER*10+3\n  WAIT SEC 0.2\n  ORDER=ORDER*10+4\nEND\n"
)


def run(tmp_path, body: str, inputs=(), **options):
    src = f"DEF PROG()\n{body}END\n{HANDLERS}"
    controller, result = run_text(tmp_path, src, DAT, inputs=inputs, **options)
    assert result.status == "ok", result.error and result.error.text
    return controller, result


def test_rising_edge_runs_the_handler(tmp_path):
    body = "  INTERRUPT DECL 21 WHEN $IN[5]==TRUE DO ON_A()\n  INTERRUPT ON 21\n  WAIT SEC 0.5\n"
    c, result = run(tmp_path, body, inputs=[(0.1, 5, True)])
    assert data(c, "HITS") == 1
    assert [e["number"] for e in result.events if e["kind"] == "interrupt"] == [21]


def test_only_the_rising_edge_fires_not_the_level(tmp_path):
    body = "  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\n  WAIT SEC 0.6\n"
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True), (0.3, 5, False), (0.4, 5, True)])
    assert data(c, "HITS") == 2


def test_condition_already_true_at_on_does_not_fire(tmp_path):
    body = "  WAIT SEC 0.1\n  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\n  WAIT SEC 0.3\n"
    c, _ = run(tmp_path, body, inputs=[(0.0, 5, True)])
    assert data(c, "HITS") == 0


def test_two_interrupts_on_one_tick_run_by_priority(tmp_path):
    body = (
        "  INTERRUPT DECL 30 WHEN $IN[5] DO ON_A()\n  INTERRUPT DECL 22 WHEN $IN[5] DO ON_B()\n"
        "  INTERRUPT ON\n  WAIT SEC 0.3\n"
    )
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True)])
    assert data(c, "ORDER") == 21  # 22 (ON_B) first, then 30 (ON_A)


def test_interrupt_off_stops_detection(tmp_path):
    body = (
        "  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\n  INTERRUPT OFF 21\n"
        "  WAIT SEC 0.3\n"
    )
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True)])
    assert data(c, "HITS") == 0


def test_disabled_interrupt_keeps_one_edge_for_enable(tmp_path):
    body = (
        "  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\n  INTERRUPT DISABLE 21\n"
        "  WAIT SEC 0.5\n  ORDER=9\n  INTERRUPT ENABLE 21\n  WAIT SEC 0.1\n"
    )
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True), (0.2, 5, False), (0.3, 5, True)])
    assert data(c, "HITS") == 1 and data(c, "ORDER") == 91


def test_interrupt_declared_in_a_subprogram_ends_with_it(tmp_path):
    body = "  ARM()\n  WAIT SEC 0.4\n"
    src = (
        f"DEF PROG()\n{body}END\n{HANDLERS}"
        "DEF ARM()\n  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\nEND\n"
    )
    c, result = run_text(tmp_path, src, DAT, inputs=[(0.2, 5, True)])
    assert result.status == "ok" and data(c, "HITS") == 0


def test_global_interrupt_outlives_its_declaring_subprogram(tmp_path):
    src = (
        f"DEF PROG()\n  ARM()\n  WAIT SEC 0.4\nEND\n{HANDLERS}"
        "DEF ARM()\n  GLOBAL INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\nEND\n"
    )
    c, result = run_text(tmp_path, src, DAT, inputs=[(0.2, 5, True)])
    assert result.status == "ok" and data(c, "HITS") == 1


def test_reserved_interrupt_number_is_a_runtime_error(tmp_path):
    src = f"DEF PROG()\n  INTERRUPT DECL 50 WHEN $IN[5] DO ON_A()\nEND\n{HANDLERS}"
    _, result = run_text(tmp_path, src, DAT)
    assert "not a user interrupt" in result.error.text


def test_more_than_sixteen_interrupts_on_is_an_error(tmp_path):
    decls = "".join(f"  INTERRUPT DECL {n} WHEN $IN[{n}] DO ON_A()\n" for n in range(4, 22))
    src = f"DEF PROG()\n{decls}  INTERRUPT ON\nEND\n{HANDLERS}"
    _, result = run_text(tmp_path, src, DAT)
    assert "more than 16 interrupts on" in result.error.text


def test_brake_outside_a_handler_is_error_1425(tmp_path):
    _, result = run_text(tmp_path, "DEF PROG()\n  BRAKE\nEND\n", DAT)
    assert result.error.number == 1425


def test_a_higher_priority_interrupt_interrupts_a_running_handler(tmp_path):
    body = (
        "  INTERRUPT DECL 30 WHEN $IN[5] DO SLOW()\n  INTERRUPT DECL 22 WHEN $IN[6] DO ON_B()\n"
        "  INTERRUPT ON\n  WAIT SEC 0.6\n"
    )
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True), (0.2, 6, True)])
    assert data(c, "ORDER") == 324  # SLOW starts, ON_B runs inside it, SLOW ends


def test_a_lower_priority_interrupt_waits_for_the_running_handler(tmp_path):
    body = (
        "  INTERRUPT DECL 22 WHEN $IN[5] DO SLOW()\n  INTERRUPT DECL 30 WHEN $IN[6] DO ON_B()\n"
        "  INTERRUPT ON\n  WAIT SEC 0.6\n"
    )
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True), (0.2, 6, True)])
    assert data(c, "ORDER") == 342  # SLOW runs to its end, then ON_B


def test_interrupt_on_a_cyclic_flag(tmp_path):
    body = (
        "  $CYCFLAG[1]=$IN[5] AND $IN[6]\n  INTERRUPT DECL 21 WHEN $CYCFLAG[1] DO ON_A()\n"
        "  INTERRUPT ON 21\n  WAIT SEC 0.5\n"
    )
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True), (0.3, 6, True)])
    assert data(c, "HITS") == 1


def test_interrupt_on_a_timer_flag_countdown(tmp_path):
    body = (
        "  INTERRUPT DECL 21 WHEN $TIMER_FLAG[3] DO ON_A()\n  $TIMER_STOP[3]=TRUE\n"
        "  $TIMER[3]=-200\n  $TIMER_STOP[3]=FALSE\n  INTERRUPT ON 21\n  WAIT SEC 0.4\n"
    )
    c, result = run(tmp_path, body)
    assert data(c, "HITS") == 1
    fired = [e["t"] for e in result.events if e["kind"] == "interrupt"]
    assert 0.19 <= fired[0] <= 0.22


def test_declaring_a_number_again_replaces_the_declaration(tmp_path):
    body = (
        "  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT DECL 21 WHEN $IN[6] DO ON_B()\n"
        "  INTERRUPT ON 21\n  WAIT SEC 0.4\n"
    )
    c, _ = run(tmp_path, body, inputs=[(0.1, 5, True), (0.2, 6, True)])
    assert (data(c, "HITS"), data(c, "ORDER")) == (0, 2)


def test_more_than_32_interrupts_declared_is_an_error(tmp_path):
    numbers = list(range(4, 40)) + [81]
    decls = "".join(f"  INTERRUPT DECL {n} WHEN $IN[{n}] DO ON_A()\n" for n in numbers[:33])
    _, result = run_text(tmp_path, f"DEF PROG()\n{decls}END\n{HANDLERS}", DAT)
    assert "more than 32 interrupts declared" in result.error.text


def test_an_edge_is_seen_between_2_and_14_ms_after_the_input_changes(tmp_path):
    delays = []
    for at in (0.1005, 0.1065, 0.1115):
        folder = tmp_path / str(at)
        folder.mkdir()
        body = "  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\n  WAIT SEC 0.3\n"
        src = f"DEF PROG()\n{body}END\n{HANDLERS}"
        _, result = run_text(folder, src, DAT, inputs=[(at, 5, True)])
        fired = next(e["t"] for e in result.events if e["kind"] == "interrupt")
        delays.append(fired - at)
    assert all(0.002 - 1e-9 <= d <= 0.014 + 1e-9 for d in delays)
    assert max(delays) - min(delays) > 0.005


def test_a_pulse_that_begins_and_ends_between_two_ticks_fires_no_interrupt(tmp_path):
    # Conditions are evaluated once per 12 ms tick (docs/model-assumptions.md, "Inputs"): an
    # input that is TRUE for 8 ms between two evaluations was never TRUE for the interrupt,
    # while the same 8 ms across an evaluation fires it.
    body = "  INTERRUPT DECL 21 WHEN $IN[5] DO ON_A()\n  INTERRUPT ON 21\n  WAIT SEC 0.3\n"
    hits = {}
    for name, at in (("between", 0.0965), ("across", 0.1045)):
        folder = tmp_path / name
        folder.mkdir()
        c, _ = run(folder, body, inputs=[(at, 5, True), (at + 0.008, 5, False)])
        hits[name] = data(c, "HITS")
    assert hits == {"between": 0, "across": 1}
