# Two commands do all set-up: `make demo` and `make test`. Both build .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint format clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,cad,vtk,cgns,batch]'
	touch $(STAMP)

EXAMPLE := examples/plate_with_hole.svg
OUT := out

demo: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/quadblock info $(EXAMPLE) --json > $(OUT)/plate_with_hole.info.json
	$(BIN)/quadblock info $(EXAMPLE) --plot $(OUT)/plate_with_hole.domain.png
	$(BIN)/quadblock singularities $(EXAMPLE) --method ma --plot $(OUT)/plate_with_hole.singularities.png
	$(BIN)/quadblock blocks $(EXAMPLE) --method ma --json --plot $(OUT)/plate_with_hole.blocks.png \
		> $(OUT)/plate_with_hole.layout.json
	$(BIN)/quadblock mesh $(EXAMPLE) --method ma \
		-o $(OUT)/plate_with_hole.vtu -o $(OUT)/plate_with_hole.vtm -o $(OUT)/plate_with_hole.msh \
		-o $(OUT)/plate_with_hole.cgns -o $(OUT)/plate_with_hole.p3d -o $(OUT)/plate_with_hole.inp \
		-o $(OUT)/plate_with_hole_case/case.foam -o $(OUT)/plate_with_hole.su2 \
		--report $(OUT)/plate_with_hole.report.json --plot $(OUT)/plate_with_hole.mesh.png \
		--plot-blocks $(OUT)/plate_with_hole.mesh-blocks.png --histograms $(OUT)/plate_with_hole.quality.png
	$(BIN)/quadblock mesh $(EXAMPLE) --method ma -q -o $(OUT)/plate_with_hole.msh \
		--report $(OUT)/plate_with_hole.report.html
	$(BIN)/quadblock mesh $(EXAMPLE) --method ma -q --extrude 0.5 --extrude-layers 4 \
		-o $(OUT)/plate_with_hole.3d.vtu -o $(OUT)/plate_with_hole_3d_case/case.foam
	$(BIN)/quadblock mesh $(EXAMPLE) --method ma --size 0.1 --size-on hole=0.015 --growth 1.15 \
		-o $(OUT)/plate_with_hole_sized.vtu -o $(OUT)/plate_with_hole_sized_case/case.foam \
		--report $(OUT)/plate_with_hole_sized.report.json --plot $(OUT)/plate_with_hole_sized.mesh.png
	$(BIN)/quadblock mesh examples/naca0012_channel.json --method ma --size 0.1 --size-on airfoil=0.01 \
		--layers airfoil:first=1e-5,ratio=1.15,count=30 -o $(OUT)/naca0012_layers.vtu \
		-o $(OUT)/naca0012_layers_case/case.foam --report $(OUT)/naca0012_layers.report.json \
		--plot $(OUT)/naca0012_layers.te.png --plot-window 0.985,-0.015,1.015,0.015
	$(BIN)/quadblock mesh examples/step_channel.json --method ma --size 0.1 \
		--layers floor:first=1e-3,ratio=1.2,count=12 -o $(OUT)/step_layers.vtu \
		--report $(OUT)/step_layers.report.json \
		--plot $(OUT)/step_layers.png --plot-window 0.9,-0.05,1.1,0.55
	$(BIN)/quadblock singularities $(EXAMPLE) --method offset --plot $(OUT)/plate_with_hole.offset-singularities.png
	$(BIN)/quadblock mesh $(EXAMPLE) --method offset -o $(OUT)/plate_with_hole.offset.vtu \
		--report $(OUT)/plate_with_hole.offset.report.json --plot $(OUT)/plate_with_hole.offset.mesh.png
	$(BIN)/quadblock batch examples/plate_with_hole.svg examples/fig10a_notch.json \
		examples/fig8_convex_arc.json --method ma --format vtu,msh --workers 2 -o $(OUT)/batch
	@echo "demo: mesh files, pictures and the quality reports are in $(OUT)/"

test: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/ruff format --check src tests bench
	$(BIN)/python -m mypy
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests bench

format: $(STAMP)
	$(BIN)/ruff format src tests bench
	$(BIN)/ruff check --fix src tests bench

clean:
	rm -rf $(VENV) out build src/*.egg-info .pytest_cache .hypothesis .mypy_cache
