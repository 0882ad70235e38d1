import json
import threading
import time

import pytest

import egosphere as eg


def without_wall_clock(text: str) -> list:
    lines = [json.loads(line) for line in text.splitlines()]
    for line in lines:
        line.pop("wall_clock_secs", None)
    return lines


@pytest.mark.parametrize("name", ["demo.toml", "two-events.toml", "experiments/habituation.toml"])
def test_the_same_stream_as_ses_run(name, scenario_path, ses_cli, tmp_path):
    out = tmp_path / "cli.jsonl"
    done = ses_cli("run", scenario_path(name), "--seed", "3", "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    results = eg.run(scenario_path(name), seed=3)
    assert without_wall_clock(results.jsonl) == without_wall_clock(out.read_text())
    # Byte for byte but the wall clock: the summary is the last line.
    assert results.jsonl.splitlines()[:-1] == out.read_text().splitlines()[:-1]
    assert results[-1]["kind"] == "summary" and results.summary["seed"] == 3
    assert len(results.of_kind("event")) == results.summary["events"]


def test_to_pandas(scenario_path):
    pd = pytest.importorskip("pandas")
    results = eg.run(scenario_path("demo.toml"))
    frame = results.to_pandas()
    assert isinstance(frame, pd.DataFrame) and len(frame) == len(results)
    foa = results.to_pandas("foa")
    assert set(foa["kind"]) == {"foa"} and {"node", "salience", "contributors"} <= set(foa.columns)


def test_a_stepped_run_gives_the_whole_runs_stream(scenario_path):
    scenario = eg.Scenario.load(scenario_path("demo.toml"))
    whole = eg.run(scenario, seed=2)
    run = eg.Run(scenario, seed=2)
    seen = []
    t = 0.0
    while not run.done:
        t += 0.37
        run.step_until(t)
        assert run.now == pytest.approx(min(t, run.duration))
        seen.extend(run.lines())
        if t < 1.0:
            assert run.joint_positions(), "the demo has a robot"
    stepped = run.finish()
    assert without_wall_clock(stepped.jsonl) == without_wall_clock(whole.jsonl)
    assert seen == [line for line in stepped[:-1]], "lines() handed out every line once"
    with pytest.raises(eg.UsageError, match="finished"):
        run.step_until(1.0)


def test_an_agent_acts_inside_a_run(scenario_path):
    run = eg.Run(scenario_path("two-events.toml"))
    run.step_until(2.0)
    before = run.ses.live_count
    run.post({"spm": "agent", "sensor": "virtual", "az": -120.0, "el": 10.0, "tags": ["beacon"],
              "confidence": 0.9})
    run.post({"spm": "agent", "sensor": "virtual", "az": -120.0, "el": 200.0})  # refused: a line
    run.define_task("find beacon", ["beacon"])
    run.set_task("find beacon", 10.0)
    run.step_until(2.5)
    assert run.ses.live_count == before + 1
    focus = run.focus()
    assert focus is not None and abs(focus.az + 120.0) < 5.0, "the agent's task draws the focus"
    lines = run.finish()
    agent = [l for l in lines.of_kind("event") if l["spm"] == "agent"]
    assert len(agent) == 1 and agent[0]["t"] == 2.0
    assert [l["reason_kind"] for l in lines.of_kind("rejected")] == ["out_of_range"]
    assert lines.of_kind("task")[-1]["name"] == "find beacon"


def test_an_agents_event_outside_the_run_is_refused(scenario_path):
    run = eg.Run(scenario_path("two-events.toml"))
    run.step_until(1.0)
    for t in (float("inf"), float("nan"), 1e6):
        with pytest.raises(eg.UsageError, match="within the run"):
            run.post({"t": t, "spm": "agent", "sensor": "virtual", "az": 0.0})
    assert run.now == 1.0, "nothing ran ahead"


def test_scenarios_load_change_and_pickle(scenario_path, repo):
    import pickle

    s = eg.Scenario.load(scenario_path("demo.toml"))
    assert s.name == "demo" and s.duration > 0
    assert eg.Scenario.from_toml(s.to_toml(), str(s.path)) == s
    assert pickle.loads(pickle.dumps(s)) == s
    changed = s.with_values({"binding.t_b": 0.5, "ses.max_edges": 1})
    assert changed.binding_options["t_b"] == 0.5 and changed.ses_options["max_edges"] == 1
    assert changed != s
    with pytest.raises(eg.ScenarioError, match="binding.t_bee.*did you mean `t_b`"):
        s.with_values({"binding.t_bee": 1.0})
    with pytest.raises(eg.ScenarioError, match="binding.t_b: is -1"):
        s.with_values({"binding.t_b": -1.0})
    with pytest.raises(TypeError):
        eg.run(42)


def test_scenario_errors_carry_the_cli_message(tmp_path, ses_cli):
    bad = tmp_path / "bad.toml"
    bad.write_text('[scenario]\nname = "x"\nduration = 5.0\n\n[ses]\nfrequncy = 14\n')
    with pytest.raises(eg.ScenarioError) as e:
        eg.Scenario.load(str(bad))
    message = str(e.value)
    assert "bad.toml:6:1" in message and "did you mean `frequency`" in message
    check = ses_cli("check", str(bad))
    assert check.returncode == 2 and message in check.stderr
    with pytest.raises(eg.ScenarioError, match="cannot read"):
        eg.Scenario.load(str(tmp_path / "missing.toml"))


def test_two_threads_run_two_scenarios_at_once(scenario_path):
    """The GIL is released while a run runs: a long run in one thread does not stop a short
    one in another from starting and finishing meanwhile."""
    long = eg.Scenario.load(scenario_path("robonaut.toml"))
    long = long.with_values({"scenario.duration": max(long.duration, 60.0)})
    short = eg.Scenario.load(scenario_path("two-events.toml"))
    expected_long = eg.run(long, seed=1).jsonl
    expected_short = eg.run(short, seed=1).jsonl
    started = threading.Event()
    out = {}

    def worker():
        started.set()
        out["long"] = eg.run(long, seed=1).jsonl

    thread = threading.Thread(target=worker)
    thread.start()
    started.wait()
    # Sleeping releases the GIL, so the worker enters its run; if the run held the GIL, this
    # thread could not wake until the whole long run was over, and would find it finished.
    time.sleep(0.2)
    short_results = [eg.run(short, seed=1).jsonl for _ in range(3)]
    long_still_running = thread.is_alive()
    thread.join()
    assert long_still_running, "the short runs waited for the long one: the GIL was held"
    assert without_wall_clock(out["long"]) == without_wall_clock(expected_long)
    for text in short_results:
        assert without_wall_clock(text) == without_wall_clock(expected_short)
