/*---------------------------------------------------------------------------*\
    jetbedDecompose: the OpenFOAM decomposition of a coupled case whose DEM ranks each
    exchange their own cells (docs/mpi.md, "Pairing with OpenFOAM").

    Reads the coupling grid (origin, dx, cells) and its blocks from system/couplingGrid:
        blocks
        {
            axis    0;           // 0 = x, 2 = z: the axis the blocks are cut along
            layers  (0 4 8);     // block b holds the grid layers [layers[b], layers[b+1])
        }
    and writes constant/cellDecomposition (the labelList of decomposePar's `manual` method):
    every mesh cell goes to the block holding its centroid's layer, so processor b holds
    exactly the cells of the coupling-grid cells DEM rank b owns. Fails, naming the cell and
    the layer, when a centroid lies outside the blocks; fails when a block gets no cell.
    Prints one line per block: its layers and mesh cells. Serial only.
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
    const label axis = blocks.axis;
    const labelList& layers = blocks.layers;
    const label nBlocks = blocks.count();

    // block of every layer
    labelList blockOf(n[axis], -1);
    for (label b = 0; b < nBlocks; ++b)
    {
        for (label l = layers[b]; l < layers[b + 1]; ++l) blockOf[l] = b;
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
        const label l = label(std::floor((C[c][axis] - origin[axis])/dx));
        if (l < 0 || l >= n[axis])
        {
            FatalErrorInFunction
                << "cell " << c << " (centroid " << C[c] << ") lies in layer " << l
                << " along axis " << axis << ", outside the coupling grid's 0.."
                << n[axis] - 1 << exit(FatalError);
        }
        decomposition[c] = blockOf[l];
        ++cellsOf[blockOf[l]];
    }
    for (label b = 0; b < nBlocks; ++b)
    {
        Info<< "block " << b << ": layers " << layers[b] << ".." << layers[b + 1]
            << " along axis " << axis << ", " << cellsOf[b] << " mesh cells" << nl;
        if (cellsOf[b] == 0)
        {
            FatalErrorInFunction
                << "block " << b << " (layers " << layers[b] << ".." << layers[b + 1]
                << ") holds no mesh cell: OpenFOAM cannot run a processor without cells"
                << exit(FatalError);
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
