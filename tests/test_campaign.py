"""tools/campaign.py judges outcomes the way its docstring says (the campaign itself is run
by hand: python tools/campaign.py)."""
import importlib.util
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
spec = importlib.util.spec_from_file_location("campaign", os.path.join(ROOT, "tools",
                                                                         "campaign.py"))
campaign = importlib.util.module_from_spec(spec)
spec.loader.exec_module(campaign)


class _Result:
    def __init__(self, success=True, values=(1.0,), message=""):
        import numpy as np

        self.success, self.values, self.message = success, np.array(values), message


def test_refusals_must_name_the_parameter():
    case = campaign.Case("p", "E=string", None, ("refuse", "E"))
    assert campaign.judge(case, ("raised", ValueError("E must be a real number")))[0] == "clear"
    assert campaign.judge(case, ("raised", ValueError("bad value")))[0] == "wrong"
    assert campaign.judge(case, ("raised", KeyError("E")))[0] == "wrong"
    assert campaign.judge(case, ("returned", object()))[0] == "wrong"


def test_runs_must_be_finite_or_stop_with_a_reason():
    case = campaign.Case("p", "run", None, ("run",))
    assert campaign.judge(case, ("returned", _Result()))[0] == "ok"
    assert campaign.judge(case, ("returned", _Result(values=(math.inf,))))[0] == "wrong"
    assert campaign.judge(case, ("returned", _Result(
        success=False, message="the domain is too short for this k; widen it")))[0] == "clear"
    from cellnet import IntegrationError

    err = IntegrationError("integration stopped at t=1: step size collapsed")
    assert campaign.judge(case, ("raised", err))[0] == "clear"
    assert campaign.judge(case, ("raised", ZeroDivisionError("x")))[0] == "wrong"


def test_the_cases_can_be_listed():
    out = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "campaign.py"), "--list",
                          "api", "extreme"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) > 200 and any(ln.startswith("api: Tissue ") for ln in lines)


def test_checks_must_hold_or_the_run_is_wrong():
    # issue 23: a silent defect returns a finite result that is still wrong
    case = campaign.Case("p", "fixed step", None, ("check", lambda r: r.values.min() > 0,
                                                   "every volume > 0"))
    assert campaign.judge(case, ("returned", _Result(values=(1.0, 0.5))))[0] == "ok"
    verdict, note = campaign.judge(case, ("returned", _Result(values=(1.0, -0.2))))
    assert verdict == "wrong" and "every volume > 0" in note
    from cellnet import IntegrationError

    err = IntegrationError("integration stopped at t=1: the output left the physical domain")
    assert campaign.judge(case, ("raised", err))[0] == "clear"
    assert campaign.judge(case, ("raised", ZeroDivisionError("x")))[0] == "wrong"


def test_the_issue23_cases_are_listed():
    out = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "campaign.py"), "--list",
                          "issue23"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    for part in ("silent defects", "tracebacks", "division"):
        assert any(ln.startswith(f"issue23: {part}") for ln in lines)
