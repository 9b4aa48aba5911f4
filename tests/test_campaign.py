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
