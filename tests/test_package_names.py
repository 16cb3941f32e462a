"""A name of the package is one thing: no function of ``quadblock`` hides a module of it.

``quadblock.batch`` was both the function and its module: ``import quadblock.batch`` gave the
function, and the module could be reached only through ``sys.modules``.
"""

from __future__ import annotations

import pkgutil
import types

import quadblock


def test_no_name_of_the_package_is_both_a_module_and_something_else():
    modules = [info.name for info in pkgutil.iter_modules(quadblock.__path__)]
    shadowed = [
        name
        for name in modules
        if hasattr(quadblock, name) and not isinstance(getattr(quadblock, name), types.ModuleType)
    ]
    assert shadowed == []


def test_the_batch_function_lives_in_the_batching_module():
    import quadblock.batching

    assert quadblock.batch is quadblock.batching.batch
