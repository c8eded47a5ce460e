/*---------------------------------------------------------------------------*\
    jetbedDecompose: the OpenFOAM decomposition of a coupled case whose DEM ranks each
    exchange their own cells (docs/mpi.md, "Pairing with OpenFOAM").

    Reads the coupling grid (origin, dx, cells) and its boxes from system/couplingGrid
    (couplingBlocks.H: the layer bounds along x, y and z; box b = ix + Px (iy + Py iz)) and
    writes constant/cellDecomposition (the labelList of decomposePar's `manual` method): every
    mesh cell goes to the box holding its centroid's cell, so processor b holds exactly the
    mesh cells of the coupling-grid cells DEM rank b owns. Fails, naming the cell and the
    layer, when a centroid lies outside the grid; fails when a box gets no cell. Prints one
    line per box: its cells and mesh cells. Serial only.
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "labelIOList.H"
#include "labelVector.H"
#include "couplingBlocks.H"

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
    const label cells[3] = {n.x(), n.y(), n.z()};
    const jetbed::CouplingBlocks blocks(jetbed::readCouplingBlocks(grid.subDict("blocks"), cells));
    const label nBlocks = blocks.count();

    // along each axis, the box index of every layer
    List<labelList> boxOf(3);
    for (int d = 0; d < 3; ++d)
    {
        boxOf[d].setSize(cells[d], -1);
        for (label i = 0; i < blocks.shape(d); ++i)
        {
            for (label l = blocks.cuts[d][i]; l < blocks.cuts[d][i + 1]; ++l) boxOf[d][l] = i;
        }
    }

    labelIOList decomposition
    (
        IOobject
        (
            "cellDecomposition",
            mesh.facesInstance(),
            mesh,
            IOobject::NO_READ,
            IOobject::NO_WRITE,
            false
        ),
        labelList(mesh.nCells(), -1)
    );
    labelList cellsOf(nBlocks, 0);
    const volVectorField& C = mesh.C();
    forAll(C, c)
    {
        label at[3];
        for (int d = 0; d < 3; ++d)
        {
            const label l = label(std::floor((C[c][d] - origin[d])/dx));
            if (l < 0 || l >= cells[d])
            {
                FatalErrorInFunction
                    << "cell " << c << " (centroid " << C[c] << ") lies in layer " << l
                    << " along axis " << d << ", outside the coupling grid's 0.."
                    << cells[d] - 1 << exit(FatalError);
            }
            at[d] = boxOf[d][l];
        }
        const label b = at[0] + blocks.shape(0)*(at[1] + blocks.shape(1)*at[2]);
        decomposition[c] = b;
        ++cellsOf[b];
    }
    for (label b = 0; b < nBlocks; ++b)
    {
        Info<< "block " << b << ": cells (" << blocks.lo(b, 0) << " " << blocks.lo(b, 1) << " "
            << blocks.lo(b, 2) << ")..(" << blocks.hi(b, 0) << " " << blocks.hi(b, 1) << " "
            << blocks.hi(b, 2) << "), " << cellsOf[b] << " mesh cells" << nl;
        if (cellsOf[b] == 0)
        {
            FatalErrorInFunction
                << "block " << b << " holds no mesh cell: OpenFOAM cannot run a processor"
                << " without cells" << exit(FatalError);
        }
    }
    // ASCII whatever the case's writeFormat: a list a user (and a test) can read
    decomposition.writeObject
    (
        IOstream::ASCII, IOstream::currentVersion, IOstream::UNCOMPRESSED, true
    );
    Info<< "wrote " << decomposition.objectPath() << " (" << mesh.nCells() << " cells, "
        << nBlocks << " processors)" << endl;
    return 0;
}
