"""ncskit.export: the controller as self-contained code for other machines.

``export_c(design, out)`` writes a C99 directory (CasADi-generated step, an allocation-free wrapper,
an example loop, Makefile and CMake) that needs neither Python nor CasADi. The pieces:

- ``digest``: which verified design the gains belong to (reads ``ncskit.verification``);
- ``operations``: what the generated step computes (operation counts, fresh state entries);
- ``header`` and ``initial_state``: the design's constants, layouts and initial state as C data;
- ``render``: the template files of ``ncskit/export/templates`` with their named placeholders;
- ``generated``: CasADi's C under the export's symbol prefix, float code calling float libm;
- ``prefix``: the symbol prefix of every C name, so that several exports link into one program;
- ``targets`` and ``cortex_m``: the machines an export is built for, and what it costs on a Cortex-M4F
  (flash, RAM, stack, instructions per step under QEMU);
- ``fmu``: the controller as an FMI 2.0 co-simulation FMU;
- ``static_checks``: the cppcheck command and its justified suppressions;
- ``output_dir``: a directory that never overwrites files another program wrote.

The layer sits above ``ncskit.simulation``: it may use design, verification and simulation, and
only the command line uses it.
"""
from .c_export import (EXPORT_FILES, HOST_TEMPLATES, REAL_TYPES, ExportResult, export_c, export_file_names,
                       exported_networked, generated_controller_function, measurement_range)
from .cortex_m import CortexMFigures, measure_cortex_m, toolchain_problem
from .digest import CertificateDigest, certificate_digest
from .initial_state import InitialStateData, initial_state_data
from .operations import fresh_state_ranges, operation_counts
from .output_dir import OutputDir
from .prefix import DEFAULT_PREFIX, validate_prefix
from .static_checks import cppcheck_command
from .targets import TARGETS
from .precision import FLOAT_ACCURACY
from .render import render_template, template_names

__all__ = [
    "export_c",
    "ExportResult",
    "EXPORT_FILES",
    "export_file_names",
    "measurement_range",
    "DEFAULT_PREFIX",
    "validate_prefix",
    "TARGETS",
    "CortexMFigures",
    "measure_cortex_m",
    "toolchain_problem",
    "cppcheck_command",
    "HOST_TEMPLATES",
    "REAL_TYPES",
    "FLOAT_ACCURACY",
    "generated_controller_function",
    "exported_networked",
    "CertificateDigest",
    "certificate_digest",
    "InitialStateData",
    "initial_state_data",
    "operation_counts",
    "fresh_state_ranges",
    "OutputDir",
    "render_template",
    "template_names",
]
