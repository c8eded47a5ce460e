/*---------------------------------------------------------------------------*\
    jetbedMeshReport: measured properties of a generated mesh, one "key = value" per line.

    Reads the coupling grid (origin, dx, cells) from system/couplingGrid and prints
      cells, hex_cells                    cell counts
      patch.<name>.faces/.area/.area_x    face count, sum |Sf|, sum |Sf_x| per patch
      zone.<name>.cells/.volume           per cellZone
      layer_area.min/.max/.mean           bed cross-section from each interior y layer:
                                          sum of cell volumes of the layer / dx (the wall is
                                          vertical, so snapping never moves points along y and
                                          every layer keeps its thickness dx)
      map.*                               centroid -> grid cell (i,j,k): largest centroid shift
                                          from the grid cell centre (in dx), grid cells holding
                                          more than one mesh cell, cells outside the grid
      volume.total                        sum of cell volumes
    Serial only (run after reconstructParMesh).
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "cellModel.H"
#include "labelVector.H"
#include "IOstreams.H"

int main(int argc, char *argv[])
{
    argList::noParallel();
    #include "setRootCase.H"
    #include "createTime.H"
    #include "createMesh.H"

    IOdictionary grid
    (
        IOobject("couplingGrid", runTime.system(), mesh, IOobject::MUST_READ, IOobject::NO_WRITE)
    );
    const vector origin(grid.get<vector>("origin"));
    const scalar dx(grid.get<scalar>("dx"));
    const labelVector n(grid.get<labelVector>("cells"));

    Sout.precision(12);
    IOstream::defaultPrecision(12);
    Info<< "cells = " << mesh.nCells() << nl;

    const cellModel& hex = cellModel::ref(cellModel::HEX);
    label nHex = 0;
    forAll(mesh.cellShapes(), celli)
    {
        if (mesh.cellShapes()[celli].model() == hex) ++nHex;
    }
    Info<< "hex_cells = " << nHex << nl;

    forAll(mesh.boundary(), patchi)
    {
        const fvPatch& p = mesh.boundary()[patchi];
        if (p.coupled()) continue;
        Info<< "patch." << p.name() << ".faces = " << p.size() << nl
            << "patch." << p.name() << ".area = " << sum(p.magSf()) << nl
            << "patch." << p.name() << ".area_x = " << sum(mag(p.Sf().component(vector::X))) << nl;
    }
    forAll(mesh.cellZones(), zonei)
    {
        const cellZone& z = mesh.cellZones()[zonei];
        scalar v = 0;
        forAll(z, i) v += mesh.V()[z[i]];
        Info<< "zone." << z.name() << ".cells = " << z.size() << nl
            << "zone." << z.name() << ".volume = " << v << nl;
    }

    // Centroid -> grid cell map, and per-layer volume.
    const label nGrid = n.x()*n.y()*n.z();
    labelList count(nGrid, 0);
    scalarField layerVol(n.y(), 0.0);
    scalar maxShift = 0;
    label outside = 0;
    forAll(mesh.C(), celli)
    {
        const vector r((mesh.C()[celli] - origin)/dx);
        const label i = label(std::floor(r.x())), j = label(std::floor(r.y())), k = label(std::floor(r.z()));
        if (i < 0 || j < 0 || k < 0 || i >= n.x() || j >= n.y() || k >= n.z())
        {
            ++outside;
            continue;
        }
        ++count[i + n.x()*(j + n.y()*k)];
        const vector shift(r - vector(i + 0.5, j + 0.5, k + 0.5));
        maxShift = max(maxShift, max(mag(shift.x()), max(mag(shift.y()), mag(shift.z()))));
        layerVol[j] += mesh.V()[celli];
    }
    label multi = 0, occupied = 0;
    forAll(count, c)
    {
        if (count[c] > 0) ++occupied;
        if (count[c] > 1) ++multi;
    }
    Info<< "map.max_shift_dx = " << maxShift << nl
        << "map.grid_cells_with_several = " << multi << nl
        << "map.grid_cells_occupied = " << occupied << nl
        << "map.cells_outside_grid = " << outside << nl;

    // Interior layers only: skip two at each end (inlet/outlet cells are not special, but the
    // first and last layers are where any stray snapping at the domain ends would show).
    scalar amin = GREAT, amax = -GREAT, asum = 0;
    label nLayers = 0;
    for (label j = 2; j < n.y() - 2; ++j)
    {
        const scalar a = layerVol[j]/dx;
        amin = min(amin, a);
        amax = max(amax, a);
        asum += a;
        ++nLayers;
    }
    // Layers that differ from the mean by more than 0.5 % (the jet ducts' layers, or a defect)
    for (label j = 2; j < n.y() - 2; ++j)
    {
        const scalar a = layerVol[j]/dx;
        if (mag(a - asum/max(nLayers, label(1))) > 0.005*asum/max(nLayers, label(1)))
        {
            Info<< "layer_area.outlier.j" << j << " = " << a << nl;
        }
    }
    Info<< "layer_area.min = " << amin << nl
        << "layer_area.max = " << amax << nl
        << "layer_area.mean = " << asum/max(nLayers, label(1)) << nl
        << "volume.total = " << gSum(mesh.V()) << nl;
    Info<< "min_cell_volume_dx3 = " << gMin(mesh.V())/pow3(dx) << nl
        << "max_cell_volume_dx3 = " << gMax(mesh.V())/pow3(dx) << endl;
    return 0;
}
