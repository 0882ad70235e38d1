import copy
import json
import pickle

import numpy as np
import pytest

import egosphere as eg


def person_and_door():
    ses = eg.Ses({"frequency": 14}, binding={"t_b": 3.0})
    ses.define_task("look at person", ["person"])
    ses.set_task("look at person", 3.0, t=0.0)
    face = ses.post({"t": 1.0, "spm": "face_detection", "sensor": "camera", "az": 30.0, "el": 5.0,
                     "tags": ["person"]})
    voice = ses.post({"t": 1.1, "spm": "sound_localization", "sensor": "microphones", "az": 31.0,
                      "el": 5.0, "latency": 0.1})
    door = ses.post({"spm": "ir_motion", "sensor": "ir", "az": -90.0, "el": 0.0}, t=1.2)
    return ses, face, voice, door


def test_the_person_wins_and_is_bound():
    ses, face, voice, door = person_and_door()
    scan = ses.scan(1.3)
    assert abs(scan.focus.az - 30.0) < 5.0
    ids = [c[0] for c in scan.focus.contributors]
    shares = [c[1] for c in scan.focus.contributors]
    assert ids[0] == face, "the task-relevant face has the largest share"
    assert shares == sorted(shares, reverse=True)
    assert abs(sum(shares) - 1.0) < 1e-9
    assert set(scan.binding.events) == {face, voice}
    assert door not in scan.binding.events
    assert ses.focus().node == scan.focus.node
    # Salience maps agree with the focus.
    salience = ses.salience()
    assert salience.shape == (ses.dome.node_count,)
    assert int(np.argmax(salience)) == scan.focus.node
    layers = ses.layers()
    np.testing.assert_allclose(layers["salience"], salience)
    assert set(layers) == {"incidence", "task_relevance", "habituation", "salience"}
    assert ses.tasks[0]["name"] == "look at person" and ses.tasks[0]["value"] == 3.0


def test_events_expire():
    ses, *_ = person_and_door()
    ses.advance(40.0)
    assert ses.live_count == 0
    assert sorted(ses.take_purged()) == [0, 1, 2]
    assert ses.focus() is None


def test_query_filters():
    ses, face, voice, door = person_and_door()
    assert [e["id"] for e in ses.query(spm="ir_motion")] == [door]
    assert {e["id"] for e in ses.query(sensors=["camera", "microphones"])} == {face, voice}
    assert [e["id"] for e in ses.query(tag="person")] == [face]
    assert {e["id"] for e in ses.query(cone=(30.0, 5.0, 5.0))} == {face, voice}
    assert {e["id"] for e in ses.query(near=(-90.0, 0.0, 1))} == {door}
    assert [e["id"] for e in ses.query(t_from=1.15)] == [door]
    assert {e["id"] for e in ses.query(within_last=0.15, sensors="ir")} == {door}
    event = ses.event(face)
    assert event["sensor"] == "camera" and event["tags"] == ["person"] and event["t_detect"] == 1.0
    assert ses.event(999) is None
    with pytest.raises(eg.UsageError, match="near"):
        ses.query(near=(1.0, 2.0))


def test_a_bad_event_raises_and_stores_nothing():
    ses, *_ = person_and_door()
    before = ses.snapshot()
    with pytest.raises(eg.EventRejected, match=r"field `el` is 95: expected degrees in \[-90, 90\]") as e:
        ses.post({"t": 2.0, "spm": "x", "sensor": "ir", "az": 0.0, "el": 95.0})
    assert e.value.kind == "out_of_range"
    with pytest.raises(eg.EventRejected, match="unknown field `azimuth`") as e:
        ses.post({"t": 2.0, "spm": "x", "sensor": "ir", "azimuth": 0.0})
    assert e.value.kind == "bad_field"
    with pytest.raises(eg.EventRejected, match="field `spm` is empty"):
        ses.post({"t": 2.0, "spm": "", "sensor": "ir", "az": 0.0})
    with pytest.raises(eg.EventRejected, match="event: az: .*(invalid type|must be real number)"):
        ses.post({"t": 2.0, "spm": "x", "sensor": "ir", "az": "north"})
    with pytest.raises(eg.UsageError, match="before the SES clock") as e:
        ses.post({"t": 0.5, "spm": "x", "sensor": "ir", "az": 0.0})
    assert e.value.kind == "clock_backwards"
    with pytest.raises(eg.EventRejected, match="no posting time"):
        ses.post({"spm": "x", "sensor": "ir", "az": 0.0})
    after = ses.snapshot()
    assert after["events"] == before["events"], "nothing stored"
    assert ses.rejected["out_of_range"] == 1 and ses.rejected["empty_field"] == 1
    assert isinstance(eg.EventRejected("x"), ValueError)


def columns(n=2000, seed=5):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 20.0, n))
    az = rng.uniform(-180.0, 180.0, n)
    el = rng.uniform(-60.0, 60.0, n)
    el[::7] = np.nan  # one-dimensional
    return t, az, el


def test_post_many_equals_posting_one_by_one():
    t, az, el = columns()
    spm = ["ir" if i % 3 else "sound" for i in range(len(t))]
    one = eg.Ses({"frequency": 14})
    ids = [one.post({"t": float(t[i]), "spm": spm[i], "sensor": spm[i], "az": float(az[i]),
                     "el": None if np.isnan(el[i]) else float(el[i]), "latency": 0.05})
           for i in range(len(t))]
    many = eg.Ses({"frequency": 14})
    got = many.post_many(t=t, az=az, el=el, spm=spm, sensor=spm, latency=0.05)
    assert got.dtype == np.int64 and list(got) == ids
    assert json.dumps(many.snapshot(), sort_keys=True) == json.dumps(one.snapshot(), sort_keys=True)
    np.testing.assert_array_equal(many.salience(), one.salience())
    # A list of dicts posts the same.
    dicts = eg.Ses({"frequency": 14})
    dicts.post_many([{"t": float(t[i]), "spm": spm[i], "sensor": spm[i], "az": float(az[i]),
                      "el": None if np.isnan(el[i]) else float(el[i]), "latency": 0.05}
                     for i in range(len(t))])
    assert json.dumps(dicts.snapshot(), sort_keys=True) == json.dumps(one.snapshot(), sort_keys=True)


def test_post_many_refuses_a_bad_batch_as_a_whole():
    t, az, el = columns(100)
    az[57] = np.inf
    ses = eg.Ses({"frequency": 8})
    with pytest.raises(eg.EventRejected, match=r"event 57: field `az` is inf") as e:
        ses.post_many(t=t, az=az, el=el, spm="ir", sensor="ir")
    assert e.value.kind == "not_finite"
    assert ses.live_count == 0 and sum(ses.rejected.values()) == 0, "nothing posted"
    backwards = t.copy()
    backwards[10] = backwards[9] - 1.0
    with pytest.raises(eg.UsageError, match="event 10: time"):
        ses.post_many(t=backwards, az=np.zeros(100), spm="ir", sensor="ir")
    with pytest.raises(eg.UsageError, match="as many"):
        ses.post_many(t=t, az=az[:50], spm="ir", sensor="ir")
    with pytest.raises(eg.UsageError, match="`spm` is required"):
        ses.post_many(t=t, az=az, sensor="ir")
    with pytest.raises(eg.EventRejected, match="event 1: .*unknown field"):
        ses.post_many([{"t": 0.0, "spm": "a", "sensor": "b", "az": 0.0}, {"t": 0.0, "spm": "a", "sensor": "b", "x": 1}])
    assert ses.live_count == 0
    # errors="skip" posts the rest and counts the refusal.
    ids = ses.post_many(t=t, az=az, el=el, spm="ir", sensor="ir", errors="skip")
    assert ids[57] == -1 and (ids >= 0).sum() == 99
    assert ses.rejected["not_finite"] == 1


def test_options_errors_name_the_field():
    with pytest.raises(eg.OptionsError, match="did you mean|unknown field `frequncy`"):
        eg.Ses({"frequncy": 14})
    with pytest.raises(eg.OptionsError, match=r"option `binding.t_b` is -1: expected seconds >= 0"):
        eg.Ses(binding={"t_b": -1.0})
    with pytest.raises(eg.OptionsError, match="habituation.b_h"):
        eg.Ses({"habituation": {"b_h": "x"}})
    with pytest.raises(eg.UsageError, match="unknown task"):
        eg.Ses().set_task("nope", 1.0)


def test_snapshot_restore_pickle_and_copy_continue_exactly():
    t, az, el = columns(500)
    a = eg.Ses({"frequency": 14, "decay": "exponential"}, binding={"t_b": 2.0})
    a.post_many(t=t[:300], az=az[:300], el=el[:300], spm="ir", sensor="ir")
    restored = eg.Ses.restore(json.loads(json.dumps(a.snapshot())), a.options, a.binding_options)
    pickled = pickle.loads(pickle.dumps(a))
    copied = copy.deepcopy(a)
    for other in (restored, pickled, copied):
        other.post_many(t=t[300:], az=az[300:], el=el[300:], spm="ir", sensor="ir")
    a.post_many(t=t[300:], az=az[300:], el=el[300:], spm="ir", sensor="ir")
    for other in (restored, pickled, copied):
        np.testing.assert_array_equal(other.salience(), a.salience())
    sa = a.scan(25.0)
    for other in (restored, pickled, copied):
        so = other.scan(25.0)
        assert (sa.focus.node, sa.focus.salience, sa.focus.contributors) == (
            so.focus.node, so.focus.salience, so.focus.contributors)
    with pytest.raises(eg.UsageError, match="snapshot"):
        eg.Ses.restore({"events": "nonsense"})


def test_keywords_and_scenarios_give_options(scenario_path):
    ses = eg.Ses({"frequency": 14, "max_edges": 1}, frequency=8)
    assert ses.dome.frequency == 8 and ses.options["max_edges"] == 1
    with pytest.raises(eg.OptionsError, match="unknown field `max_edge`"):
        eg.Ses(max_edge=1)
    scenario = eg.Scenario.load(scenario_path("demo.toml"))
    from_scenario = eg.Ses.from_scenario(scenario)
    assert from_scenario.options == scenario.ses_options
    assert from_scenario.binding_options == scenario.binding_options
    assert [t["name"] for t in from_scenario.tasks] and all(t["value"] == 0.0 for t in from_scenario.tasks)
