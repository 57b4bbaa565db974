"""FMU export (FMI 2.0 co-simulation and model exchange, FMI 3.0 co-simulation): see
docs/fmu.md.  `package.export` is `hlc fmu`; `variables` numbers the FMU's variables like the C
wrapper (runtime/fmi); `model_description` writes modelDescription.xml."""

from hlc.fmu.package import FmuResult, export, export_plan, model_identifier

__all__ = ["FmuResult", "export", "export_plan", "model_identifier"]
