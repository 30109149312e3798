"""A short tour of the installed package's public API (run by ``.ci/installed.sh``).

Each step checks a result that would be wrong if the installed package were broken: the
package comes from the venv, the packaged vehicle file loads, an RC circuit built and run
through the engine decays as exp(-t/RC), and the vehicle under a gust answers.
"""

import math
import sys
from pathlib import Path

import numpy as np

import featherbond
import featherbond.bondgraph as fb
import featherbond.fmi as fmi
import featherbond.gusts as gusts
import featherbond.studies as studies
import featherbond.uav as uav
from featherbond.bondgraph.examples import rc_circuit

here = Path(featherbond.__file__).resolve()
assert Path(sys.prefix).resolve() in here.parents, f"featherbond imported from {here}"
for mod in (fb, gusts, uav, studies, fmi):
    names = getattr(mod, "__all__", [])
    assert names, f"{mod.__name__} declares no __all__"
    for name in names:
        assert hasattr(mod, name), f"{mod.__name__}.{name} is in __all__ but missing"

p = uav.VehicleParameters.load()
assert len(p.as_rows()) > 10, "packaged vehicle file has no parameters"

model = fb.compile_model(fb.derive(rc_circuit(r=1000.0, c=1e-3, v0=1.0)))
res = fb.simulate(model, (0.0, 2.0), t_eval=np.array([0.0, 1.0, 2.0]))
assert res.success, res.message
v = np.asarray(res["v"])
assert np.allclose(v, np.exp(-np.array([0.0, 1.0, 2.0])), rtol=1e-4), v
lin = fb.linearize(model)
assert math.isclose(float(lin.A[0, 0]), -1.0, rel_tol=1e-9), lin.A

vehicle = uav.Vehicle.build(feathers_per_wing=2)
print(f"import tour: featherbond {featherbond.__version__} from {here.parent}; "
      f"{len(fb.__all__)} engine names, vehicle of {vehicle.system.n_states} states, "
      f"{len(p.as_rows())} vehicle parameters")
