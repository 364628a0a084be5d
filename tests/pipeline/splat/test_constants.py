import re

from pipeline.splat import constants, cpu

SHARED = ("FOV_CLAMP", "TILE", "ALPHA_MIN", "ALPHA_MAX", "T_MIN")  # the C++ kernels' copies of constants.py


def test_the_cpp_kernels_use_the_constants_of_the_python_backends():
    text = "".join(source.read_text() for source in cpu.SOURCES)
    found = {name: eval(expr, {}) for name, expr in  # literals and their quotients only
             re.findall(r"constexpr\s+(?:double|int64_t)\s+(\w+)\s*=\s*([^;]+);", text) if name in SHARED}
    assert found == {name: getattr(constants, name) for name in SHARED}
    assert "T(0.3)" not in text  # the clamp has no literal copy
