#!/usr/bin/env python3
"""Writes the stretch-then-activate agreement cases of issue 19 (tests/fem_febio.rs): a 10 x 5 x 5 mm
box of FEBio's muscle material with an oblique fibre, clamped on x = 0, stretched by 1 mm on x = 10
(t 0..1), then fully activated (t 1..2); TET4 and HEX8, coarse (2 x 1 x 1 cells) and fine
(6 x 3 x 3), with g1 = g2 = 0.05 MPa; and the fine TET4 with g1 = g2 = 0.005 MPa, which FEBio
cannot take to full activation (the `_soft` case). Lofl = 1.05, so that the undeformed state is
not on the passive fibre's kink at lambda = Lofl (there the first tangent has the passive fibre
stiffness or not by the round-off of lambda, which FEBio and fascicle compute differently).
The FEBio logfiles beside them were written by FEBio 4 (febiosoftware/FEBio at 65622b5, built on
the project's 2-core machine) from these files: `febio4 -i CASE.feb -silent`.
Run: python3 make_cases.py (writes the five .feb files into this folder)."""
import os

HERE = os.path.dirname(os.path.abspath(__file__))
SIZE = (10.0, 5.0, 5.0)
# Kuhn split of a cell into six positive tetrahedra (local corners 1..8 = (x, y, z) bits).
TETS = [(1, 2, 4, 8), (1, 6, 2, 8), (1, 4, 3, 8), (1, 3, 7, 8), (1, 5, 6, 8), (1, 7, 5, 8)]


def case(kind, cells, g=0.05, suffix=""):
    nx, ny, nz = cells
    nid = lambda i, j, k: 1 + i + (nx + 1) * (j + (ny + 1) * k)
    nodes = []
    for k in range(nz + 1):
        for j in range(ny + 1):
            for i in range(nx + 1):
                x = (SIZE[0] * i / nx, SIZE[1] * j / ny, SIZE[2] * k / nz)
                nodes.append((nid(i, j, k), x))
    elems = []
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                c = {b + 1: nid(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1)) for b in range(8)}
                if kind == "hex8":
                    elems.append([c[1], c[2], c[4], c[3], c[5], c[6], c[8], c[7]])
                else:
                    elems.extend([[c[a] for a in t] for t in TETS])
    x0 = [nid(0, j, k) for k in range(nz + 1) for j in range(ny + 1)]
    x1 = [nid(nx, j, k) for k in range(nz + 1) for j in range(ny + 1)]
    name = f"S_{kind}_{'x'.join(map(str, cells))}{suffix}"
    node_xml = "".join(f'\t\t\t<node id="{n}">{x[0]:g},{x[1]:g},{x[2]:g}</node>\n' for n, x in nodes)
    elem_xml = "".join(f'\t\t\t<elem id="{e + 1}">{",".join(map(str, c))}</elem>\n' for e, c in enumerate(elems))
    text = f"""<?xml version="1.0" encoding="ISO-8859-1"?>
<febio_spec version="4.0">
	<Module type="solid"/>
	<Control>
		<analysis>STATIC</analysis>
		<time_steps>20</time_steps>
		<step_size>0.1</step_size>
		<plot_zero_state>0</plot_zero_state>
		<output_level>OUTPUT_MAJOR_ITRS</output_level>
		<time_stepper type="default">
			<max_retries>5</max_retries>
			<opt_iter>10</opt_iter>
			<dtmin>0.001</dtmin>
			<dtmax>0.1</dtmax>
			<aggressiveness>0</aggressiveness>
			<cutback>0.5</cutback>
			<dtforce>0</dtforce>
		</time_stepper>
		<solver type="solid">
			<symmetric_stiffness>symmetric</symmetric_stiffness>
			<max_refs>15</max_refs>
			<diverge_reform>1</diverge_reform>
			<reform_each_time_step>1</reform_each_time_step>
			<min_residual>1e-20</min_residual>
			<dtol>0.001</dtol>
			<etol>0.01</etol>
			<rtol>0</rtol>
			<lstol>0.9</lstol>
			<qn_method type="BFGS">
				<max_ups>10</max_ups>
			</qn_method>
		</solver>
	</Control>
	<Material>
		<material id="1" name="muscle" type="muscle material">
			<density>1</density>
			<k>10.0</k>
			<g1>{g}</g1>
			<g2>{g}</g2>
			<g3>0</g3>
			<p1>0.05</p1>
			<p2>6.6</p2>
			<Lofl>1.05</Lofl>
			<smax>0.3</smax>
			<lam_max>1.4</lam_max>
			<activation lc="2">1</activation>
			<fiber type="vector"><vector>0.9578262852,0.2873478856,0</vector></fiber>
		</material>
	</Material>
	<Mesh>
		<Nodes name="obj">
{node_xml}		</Nodes>
		<Elements type="{kind}" name="Part1">
{elem_xml}		</Elements>
		<NodeSet name="x0">{",".join(map(str, x0))}</NodeSet>
		<NodeSet name="x1">{",".join(map(str, x1))}</NodeSet>
	</Mesh>
	<MeshDomains>
		<SolidDomain name="Part1" mat="muscle"/>
	</MeshDomains>
	<Boundary>
		<bc name="clamp" node_set="x0" type="zero displacement">
			<x_dof>1</x_dof>
			<y_dof>1</y_dof>
			<z_dof>1</z_dof>
		</bc>
		<bc name="pull" node_set="x1" type="prescribed displacement">
			<dof>x</dof>
			<value lc="1">1.0</value>
			<relative>0</relative>
		</bc>
	</Boundary>
	<LoadData>
		<load_controller id="1" type="loadcurve">
			<interpolate>LINEAR</interpolate>
			<extend>CONSTANT</extend>
			<points>
				<pt>0,0</pt>
				<pt>1,1</pt>
				<pt>2,1</pt>
			</points>
		</load_controller>
		<load_controller id="2" type="loadcurve">
			<interpolate>LINEAR</interpolate>
			<extend>CONSTANT</extend>
			<points>
				<pt>0,0</pt>
				<pt>1,0</pt>
				<pt>2,1</pt>
			</points>
		</load_controller>
	</LoadData>
	<Output>
		<logfile>
			<node_data data="Rx;Ry;Rz" delim="," node_set="x1" file="{name}_Rx1.txt"/>
			<node_data data="Rx;Ry;Rz" delim="," node_set="x0" file="{name}_Rx0.txt"/>
			<node_data data="ux;uy;uz" delim="," node_set="x1" file="{name}_u1.txt"/>
		</logfile>
	</Output>
</febio_spec>
"""
    with open(os.path.join(HERE, name + ".feb"), "w") as f:
        f.write(text)
    return name


if __name__ == "__main__":
    for kind in ("tet4", "hex8"):
        for cells in ((2, 1, 1), (6, 3, 3)):
            print(case(kind, cells))
    print(case("tet4", (6, 3, 3), g=0.005, suffix="_soft"))
