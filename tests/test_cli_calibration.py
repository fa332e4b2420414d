"""End to end through the command line: synthetic lab files in CSV, FIT and TCX, and the real
third-party files, read, fitted and reported as JSON.

The fits' own tests (test_three_minute_test.py, test_recovery.py) pin the methods on arrays;
these pin the whole path a coach takes: file → reader → 1 Hz series → fit → JSON keys.
"""

import json

import numpy as np
import pytest

from pacinglab.io import read_activity

from support.subjects import TABLE_II
from support.synthetic import (
    ERGOMETER_NOISE_W,
    TOLERANCE_NOISE_W,
    synthetic_power_curve_rides,
    synthetic_three_minute_test,
)
from support.synthetic_intervals import NOISE_W, PROTOCOLS, synthetic_interval_test
from support.writers import write_csv, write_fit, write_tcx

WRITERS = {"csv": write_csv, "fit": write_fit, "tcx": write_tcx}


def run_json(cli, *argv):
    code, out, err = cli(*argv, "--json")
    assert code == 0, err
    return json.loads(out)


@pytest.mark.parametrize("file_format", sorted(WRITERS))
@pytest.mark.parametrize("subject", sorted(TABLE_II))
def test_fit_3mt_meets_the_tolerances_from_every_file_format(tmp_path, cli, subject, file_format):
    # The tolerances of the calibration: CP within 1.5 W, AWC within 2 %, alpha within 5 %.
    # FIT and TCX store whole watts, which adds 1/√12 = 0.29 W of rounding noise to the
    # generator's own; the tolerances stay ≥ 2.7 standard errors (tests/support/synthetic.py).
    p = TABLE_II[subject]
    noise_w = TOLERANCE_NOISE_W if subject == 9 else ERGOMETER_NOISE_W
    time_s, power_w = synthetic_three_minute_test(
        p["cp_w"], p["awc_j"], p["alpha_per_s"], seed=subject, noise_w=noise_w
    )
    path = WRITERS[file_format](tmp_path / f"3mt.{file_format}", time_s, power_w)
    fit = run_json(cli, "fit", "3mt", path)
    assert fit["cp_w"] == pytest.approx(p["cp_w"], abs=1.5)
    assert fit["awc_j"] == pytest.approx(p["awc_j"], rel=0.02)
    assert fit["alpha_per_s"] == pytest.approx(p["alpha_per_s"], rel=0.05)
    assert isinstance(fit["warnings"], list)
    assert {"r_squared", "residual_w", "cp_naive_w", "awc_naive_j"} <= fit.keys()


def test_fit_3mt_writes_the_athlete_file(tmp_path, cli):
    p = TABLE_II[14]
    time_s, power_w = synthetic_three_minute_test(
        p["cp_w"], p["awc_j"], p["alpha_per_s"], seed=3, noise_w=ERGOMETER_NOISE_W
    )
    path = write_fit(tmp_path / "3mt.fit", time_s, power_w)
    athlete = tmp_path / "athlete.json"
    code, out, _ = cli("fit", "3mt", path, "--update-athlete", athlete)
    assert code == 0 and "CP" in out
    written = json.loads(athlete.read_text())
    assert written["cp_w"] == pytest.approx(242, abs=1.5)
    assert written["mass_kg"] == 70.0  # the defaults fill in what a 3MT cannot tell
    # the fit's standard errors go beside its values; a CP typed in later has none
    code, out, _ = cli("fit", "3mt", path, "--json")
    fitted = json.loads(out)
    for key in ("cp_se_w", "awc_se_j", "alpha_se_per_s"):
        assert written[key] == pytest.approx(fitted[key]) and written[key] > 0.0
    from pacinglab.athlete_profile import update_athlete

    update_athlete(athlete, cp_w=250.0)
    written = json.loads(athlete.read_text())
    assert written["cp_se_w"] is None and written["awc_se_j"] == pytest.approx(fitted["awc_se_j"])


@pytest.mark.parametrize("subject", sorted(TABLE_II))
def test_fit_recovery_meets_the_tolerances_through_files(tmp_path, cli, subject):
    # a within 0.01 and b within 3 W; the protocols (support/synthetic_intervals.py) include tests
    # whose recovery refills the tank, which the fit must leave out. Files alternate between the
    # three formats so that every reader carries interval tests.
    p = TABLE_II[subject]
    formats = sorted(WRITERS)
    paths = []
    for i, (recovery_power_w, recovery_s) in enumerate(PROTOCOLS[subject]):
        time_s, power_w = synthetic_interval_test(
            p["cp_w"],
            p["awc_j"],
            p["alpha_per_s"],
            p["recovery_a"],
            p["recovery_b_w"],
            recovery_power_w=recovery_power_w,
            recovery_s=recovery_s,
            seed=100 * subject + i,
            noise_w=NOISE_W.get(subject, 2.0),
        )
        file_format = formats[i % 3]
        paths.append(WRITERS[file_format](tmp_path / f"t{i}.{file_format}", time_s, power_w))
    fit = run_json(
        cli, "fit", "recovery", *paths, "--cp-w", p["cp_w"], "--awc-j", p["awc_j"],
        "--alpha-per-s", p["alpha_per_s"],
    )  # fmt: skip
    assert fit["recovery_a"] == pytest.approx(p["recovery_a"], abs=0.01)
    assert fit["recovery_b_w"] == pytest.approx(p["recovery_b_w"], abs=3.0)
    assert len(fit["tests"]) == len(paths)
    saturated = [t for t in fit["tests"] if t["saturated"]]
    assert saturated, "every protocol holds at least one test that refills the tank"
    assert any("left out" in w or "saturat" in w for w in fit["warnings"])


def test_fit_recovery_with_one_recovery_power_exits_2_with_the_reason(tmp_path, cli):
    p = TABLE_II[14]
    paths = []
    for i, recovery_s in enumerate((120, 180)):
        time_s, power_w = synthetic_interval_test(
            p["cp_w"], p["awc_j"], p["alpha_per_s"], p["recovery_a"], p["recovery_b_w"],
            recovery_power_w=160, recovery_s=recovery_s, seed=i,
        )  # fmt: skip
        paths.append(write_csv(tmp_path / f"t{i}.csv", time_s, power_w))
    code, out, err = cli("fit", "recovery", *paths, "--cp-w", 242, "--awc-j", 7841, "--json")
    assert code == 2
    assert json.loads(out)["recovery_a"] is None  # the per-test details are still printed
    assert "two or more recovery powers" in err and len(err.strip().splitlines()) == 1


def test_fit_recovery_names_a_refused_file_once(tmp_path, cli):
    path = write_csv(tmp_path / "easy.csv", np.arange(1800.0), np.full(1800, 150.0))
    code, out, err = cli("fit", "recovery", path, "--cp-w", 242, "--awc-j", 7841)
    assert code == 2 and out == ""
    assert err == f"pacinglab: {path}: no effort above CP (242 W) lasting 30 s or more: " + (
        "the interval test needs 2 min at CP4 = 275 W after the warm-up\n"
    )


def test_fit_recovery_without_cp_says_where_to_get_it(tmp_path, cli):
    path = write_csv(tmp_path / "t.csv", np.arange(600.0), np.full(600, 100.0))
    code, _, err = cli("fit", "recovery", path)
    assert code == 2 and "--cp-w and --awc-j" in err


def test_fit_curve_recovers_cp_and_w_prime_from_rides(tmp_path, cli):
    # Rides holding maximal efforts P = CP + W'/t (Eq. 1) at 2-20 min: the 2-parameter fit is
    # exact up to the FIT file's whole-watt rounding (≤ 0.5 W on each effort's power).
    rides = synthetic_power_curve_rides(300.0, 20000.0, (120, 300, 600, 1200))
    paths = [write_fit(tmp_path / f"r{i}.fit", np.arange(r.size, dtype=float), r)
             for i, r in enumerate(rides)]  # fmt: skip
    fit = run_json(cli, "fit", "curve", *paths, "--durations-s", "120,300,600,1200")
    two = fit["two_parameter"]
    assert two["cp_w"] == pytest.approx(300.0, abs=1.0)
    assert two["w_prime_j"] == pytest.approx(20000.0, rel=0.02)


def test_wbal_runs_every_model_on_a_ride(tmp_path, cli):
    # 10 min at CP + 5 W spends 3000 J in every model that spends linearly above CP (Eq. 3)
    time_s = np.arange(900.0)
    power_w = np.where(time_s < 600, 247.0, 100.0)
    ride = write_csv(tmp_path / "ride.csv", time_s, power_w)
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps({k: TABLE_II[14][k] for k in TABLE_II[14]}))
    document = run_json(cli, "wbal", ride, "--athlete", athlete, "--model", "all")
    assert set(document["models"]) == {"paper", "skiba-integral", "skiba-differential", "bartram"}
    paper = document["models"]["paper"]
    assert paper["min_w_j"] == pytest.approx(7841 - 3000, abs=1e-6)
    assert paper["min_time_s"] == 600
    single = run_json(cli, "wbal", ride, "--athlete", athlete, "--model", "paper")
    assert single["w_j"] == paper["w_j"] and len(single["time_s"]) == 901


def test_wbal_warns_when_the_ride_is_far_harder_than_the_profile(tmp_path, cli, athlete):
    # 10 min at CP + 58 W spend 34.8 kJ above CP, 4.4 times Sub 14's AWC: W' reaches −26959 J
    ride = write_csv(
        tmp_path / "ride.csv", np.arange(900.0), np.where(np.arange(900) < 600, 300.0, 0.0)
    )
    code, out, _ = cli("wbal", ride, "--athlete", athlete, "--model", "paper")
    assert code == 0
    assert "  warning: W' balance (paper model) falls to -26959 J (-344 % of AWC) at 0:10:00" in out
    document = run_json(cli, "wbal", ride, "--athlete", athlete)
    # Bartram's time constant for D_CP = 242 W is 2287.2·242^−0.688 = 52.4 s: the balance only
    # falls to 7841 − 58·52.4·(1 − e^(−600/52.4)) = 4802 J, so that model alone does not warn
    for name, result in document["models"].items():
        starts = [w.split(" falls to")[0] for w in result["warnings"]]
        assert starts == ([] if name == "bartram" else [f"W' balance ({name} model)"]), name


def test_wbal_paper_model_without_recovery_parameters_says_what_to_run(tmp_path, cli):
    ride = write_csv(tmp_path / "ride.csv", np.arange(60.0), np.full(60, 250.0))
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps({"cp_w": 242, "awc_j": 7841}))
    code, _, err = cli("wbal", ride, "--athlete", athlete, "--model", "paper")
    assert code == 2 and "pacinglab fit recovery" in err
    document = run_json(cli, "wbal", ride, "--athlete", athlete)  # all: paper is skipped
    assert "paper" in document["skipped"] and "skiba-integral" in document["models"]


# --- the real third-party files ------------------------------------------------------------


@pytest.mark.parametrize("name", ["bsx-ramp-test-fitcsv.csv", "peripedal-step-test.csv"])
def test_real_ramp_and_step_tests_are_refused_as_3mt(shared_data, cli, name):
    code, _, err = cli("fit", "3mt", shared_data / "tests" / name)
    assert code == 2
    assert "not a 3-minute all-out test" in err and name in err
    assert len(err.strip().splitlines()) == 1


def _real_files(shared_data):
    return sorted((shared_data / "rides").iterdir()) + sorted((shared_data / "tests").iterdir())


def test_no_real_ride_or_exercise_test_is_taken_for_a_3mt(shared_data, cli, tmp_path):
    # None of them is a 3MT (MANIFEST.md); each is refused on one line and writes nothing
    athlete = tmp_path / "athlete.json"
    for path in _real_files(shared_data):
        code, out, err = cli("fit", "3mt", path, "--update-athlete", athlete)
        assert code == 2, f"{path.name}: {out}"
        assert err.startswith(f"pacinglab: {path}: ") and len(err.strip().splitlines()) == 1
        assert not athlete.exists()


@pytest.mark.parametrize(
    ("name", "reasons"),
    [
        # fitted as CP 362.8 W, alpha 0.548 1/s, R² 0.53 before the checks
        (
            "sweatpy-ardennes-4078723797.fit",
            ["residual is 45 W RMS, 12 % of CP", "within 2 s of the peak (alpha 0.548 1/s)",
             "alpha_per_s = 0.5480 1/s lies outside the athlete range 0.001–0.5 1/s"],
        ),
        # fitted as CP 337 W with the paper's area above CP at −1567 J
        (
            "Edge810-Vector-2013-08-16-15-35-10.fit",
            ["paper's area above CP (Fig. 2) is -1567 J", "residual is 53 W RMS, 16 % of CP"],
        ),
    ],
)  # fmt: skip
def test_real_rides_once_fitted_as_3mt_are_refused_with_the_reasons(
    shared_data, cli, name, reasons
):
    code, _, err = cli("fit", "3mt", shared_data / "rides" / name)
    assert code == 2
    assert "this is not a 3-minute all-out test, so nothing was fitted" in err
    for reason in reasons:
        assert reason in err


def test_ordinary_rides_are_not_fitted_as_interval_tests(shared_data, cli, athlete):
    # Six rides once gave a line (w_rec down to −7496 J); the first is refused with the reason
    names = [
        "20130717_143733.fit",
        "2019-02-17-062644-ELEMNT-297E-195-0.fit",
        "Edge810-Vector-2013-08-16-15-35-10.fit",
        "Karoo-Botley_BW_Swanmore_Wickham-2025-05-09-1238.fit",
        "UrbanBiker2019-04-18_16-12.gpx",
        "Weather_XDATA_2016_02_06_13_01_22.fit",
    ]
    paths = [shared_data / "rides" / name for name in names]
    code, out, err = cli("fit", "recovery", *paths, "--athlete", athlete)
    assert code == 2 and out == ""
    assert err.startswith(f"pacinglab: {paths[0]}: this is not an interval test: it holds 13 ")
    assert err.count(names[0]) == 1 and len(err.strip().splitlines()) == 1


def test_the_step_test_is_not_an_interval_test(shared_data, cli, athlete):
    # Once reported as "w_rec = 54537 J is within 207 J of the 44422 J spent"
    path = shared_data / "tests" / "peripedal-step-test.csv"
    code, _, err = cli("fit", "recovery", path, "--athlete", athlete)
    assert code == 2
    assert "this is not an interval test: its first effort above CP (242 W) lasts 900 s" in err


@pytest.mark.parametrize("cp_w", [241.94, 242, 243])
def test_the_ramp_test_is_not_an_interval_test_with_one_reason_for_any_cp(shared_data, cli, cp_w):
    # Once "the recovery lasts 13 s" at CP 242 W and "3 efforts above CP" at 243 W: a ramp
    # test only rises, which needs no CP to see (tests/test_recovery.py has its numbers)
    path = shared_data / "tests" / "bsx-ramp-test-fitcsv.csv"
    code, out, err = cli("fit", "recovery", path, "--cp-w", cp_w, "--awc-j", 7841)
    assert code == 2 and out == ""
    assert err.startswith(f"pacinglab: {path}: this is not an interval test: its power rises ")
    assert err.rstrip().endswith(
        "and never falls back: no 30 s of it lie 10 % or more below an earlier 2 min, so it "
        "holds no recovery; an interval test (Fig. 4) rides 2 min at CP4, recovers below CP "
        "for 2–15 min, then rides a 3-minute all-out"
    )


def test_info_reads_or_refuses_every_real_file(shared_data, cli):
    files = _real_files(shared_data)
    assert len(files) == 10  # MANIFEST.md lists 8 rides and 2 tests
    for path in files:
        code, out, err = cli("info", path, "--json")
        assert code == 0, f"{path.name}: {err}"
        summary = json.loads(out)
        assert summary["duration_s"] > 1000 and summary["max_power_w"] < 3000, path.name


def test_wbal_on_a_real_hilly_ride(shared_data, tmp_path, cli):
    # The Ardennes ride (139 min, mean 219 W) with Sub 14's calibration: every model starts
    # from a full tank and the paper's model never exceeds AWC (it is capped there, Eq. 10).
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps(TABLE_II[14]))
    ride = shared_data / "rides" / "sweatpy-ardennes-4078723797.fit"
    document = run_json(cli, "wbal", ride, "--athlete", athlete)
    for name, result in document["models"].items():
        assert result["w_j"][0] == 7841, name
        assert max(result["w_j"]) <= 7841 + 1e-9, name
        assert result["min_w_j"] == min(result["w_j"]), name
    # Sub 14's profile is far below this rider: the paper's model reaches −284524 J, −3629 %
    assert document["models"]["paper"]["warnings"][0].startswith(
        "W' balance (paper model) falls to -284524 J (-3629 % of AWC) at 2:14:48"
    )
    # one value per second of the 1 Hz grid plus the start (w_j[0] is the full tank)
    last_record_s = int(read_activity(ride).time_s[-1])
    assert len(document["models"]["paper"]["time_s"]) == last_record_s + 2


def test_info_on_a_course_file_points_to_course_info(tmp_path, cli):
    # A course CSV (distance and elevation, no time) is not a ride: `info` keeps the reader's
    # own reason and names the command that reads it; a file that is neither gets no pointer.
    course = tmp_path / "course.csv"
    course.write_text("distance_m,elevation_m\n0,100\n500,105\n1000,103\n")
    code, _, err = cli("info", course)
    assert code == 2
    assert "no time column" in err
    assert f"pacinglab course info {course}" in err
    neither = tmp_path / "neither.csv"
    neither.write_text("colour,size\nred,3\n")
    code, _, err = cli("info", neither)
    assert code == 2
    assert "course info" not in err
