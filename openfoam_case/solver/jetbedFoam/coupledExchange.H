/*---------------------------------------------------------------------------*\
    coupledExchange.H - the fluid side of the coupling protocol (coupling/PROTOCOL.md, v1)
    for jetbedFoam, through the coupling library's C ABI (coupling/c_abi/include/coupling.h).

    Map: every OpenFOAM cell belongs to the coupling-grid cell (system/couplingGrid) holding
    its centroid. The fluid volume of a grid cell is the sum of the volumes of its OpenFOAM
    cells; fluid fraction = that / dx^3 (clipped to 1) is sent once at the handshake.
    Per step: u_g and grad p are gathered to the grid volume-weighted (sum V_c f_c / sum V_c),
    sent with t_k and the step dt_f the fluid is about to take; eps_g, beta, beta*u_p of the
    grid cell are copied to each of its OpenFOAM cells (piecewise constant).

    Parallel, paired (system/couplingGrid has a `blocks` entry: the layer bounds along x, y
    and z, couplingBlocks.H; written by `jetbed couple --ranks R [--grid G]` with R OpenFOAM
    processors, the case decomposed by jetbedDecompose so that processor b holds exactly the
    cells of box b): every processor is the fluid side of its own session with DEM rank b, on
    channels RUN_rB, with its box as a grid of its own (origin at the box's lower corner), the same
    messages as a one-process run, and nothing gathered: no rank holds the whole grid's
    fields. A cell whose centroid lies outside its processor's block stops the run.

    Parallel, gathered (no `blocks`, mpirun -np N): the master gathers. Each rank keeps the sorted list of grid cells
    its own cells touch (fixed for the run) and sends only those values (6 per touched cell)
    to the master, which accumulates them in the loaned shared-memory sample and is the only
    process that talks to the DEM side; the answer goes back to each rank for its touched
    cells only. Why: the protocol has exactly one fluid publisher/subscriber per run (QoS 1:1),
    the DEM side expects one whole-grid message per step, and a grid cell cut by a processor
    boundary needs contributions from both ranks before it is complete; the gather moves
    ~11 doubles per touched grid cell per step, small beside the solve.

    Every call into the library is made with the floating-point environment saved and the
    traps cleared (FpGuard), and restored on return.

    Restart: every time folder the coupled solver writes (writeInterval, and each
    checkpointEvery fluid steps of system/controlDict) gets TIME/uniform/couplingStep (on every
    rank: processorN/TIME/uniform/ when decomposed) with the fluid step K completed at that
    time, the exact time and deltaT (17 significant digits, so they read back bit for bit; the
    time folder's name has only timePrecision digits). Started from such a folder, the solver
    restores that time and deltaT and continues the protocol's step count at K.
\*---------------------------------------------------------------------------*/

#include "coupling.h"
#include "couplingBlocks.H"
#include "Map.H"
#include "DynamicList.H"
#include "IPstream.H"
#include "OPstream.H"
#include <cfenv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace
{

//- What TIME/uniform/couplingStep records: the fluid steps completed at TIME, its exact time
//  value and the deltaT of the step that ended there (s).
struct CouplingStepRecord
{
    Foam::label step;
    double time;
    double deltaT;
};

//- Path of the couplingStep file of the current time folder (this rank's).
Foam::fileName couplingStepPath(const Foam::Time& runTime)
{
    return runTime.timePath()/"uniform"/"couplingStep";
}

//- Writes TIME/uniform/couplingStep for the current time (every rank writes its own).
void writeCouplingStep(const Foam::Time& runTime, Foam::label step)
{
    const Foam::fileName dir(runTime.timePath()/"uniform");
    Foam::mkDir(dir);
    char t[64], dt[64];
    std::snprintf(t, sizeof t, "%.17g", runTime.value());
    std::snprintf(dt, sizeof dt, "%.17g", runTime.deltaTValue());
    const std::string path(couplingStepPath(runTime));
    const std::string tmp(path + ".tmp");
    {
        std::ofstream os(tmp);
        os << "// jetbedFoam: coupled-run restart record of this time folder\n"
           << "step    " << step << ";\n"
           << "time    " << t << ";\n"
           << "deltaT  " << dt << ";\n";
        if (!os)
        {
            FatalErrorInFunction << "cannot write " << tmp << Foam::exit(Foam::FatalError);
        }
    }
    std::rename(tmp.c_str(), path.c_str());
}

//- Reads the current time folder's couplingStep; false if there is none.
bool readCouplingStep(const Foam::Time& runTime, CouplingStepRecord& rec)
{
    const std::string path(couplingStepPath(runTime));
    std::ifstream is(path);
    if (!is) return false;
    bool haveStep = false, haveTime = false, haveDt = false;
    std::string key, value;
    while (is >> key)
    {
        if (key.rfind("//", 0) == 0) { std::getline(is, value); continue; }
        if (!(is >> value)) break;
        if (!value.empty() && value.back() == ';') value.pop_back();
        char* end = nullptr;
        if (key == "step") { rec.step = Foam::label(std::strtoll(value.c_str(), &end, 10)); haveStep = *end == 0; }
        else if (key == "time") { rec.time = std::strtod(value.c_str(), &end); haveTime = *end == 0; }
        else if (key == "deltaT") { rec.deltaT = std::strtod(value.c_str(), &end); haveDt = *end == 0; }
    }
    if (!(haveStep && haveTime && haveDt && rec.step >= 0 && rec.deltaT > 0))
    {
        FatalErrorInFunction
            << path << ": expected entries step (>= 0), time and deltaT (> 0)"
            << Foam::exit(Foam::FatalError);
    }
    return true;
}

//- Saves OpenFOAM's FP environment (traps included) and clears the traps for the scope.
struct FpGuard
{
    std::fenv_t env;
    FpGuard() { std::feholdexcept(&env); }
    ~FpGuard() { std::fesetenv(&env); }
    FpGuard(const FpGuard&) = delete;
    FpGuard& operator=(const FpGuard&) = delete;
};

//- Text of the library's last error (copied while the traps are off).
Foam::string cplError()
{
    FpGuard g;
    const char* e = cpl_last_error();
    return Foam::string(e ? e : "");
}

class CoupledExchange
{
    const Foam::fvMesh& mesh_;
    Foam::word run_;
    Foam::vector origin_;                  // of this rank's session grid (m)
    Foam::scalar dx_;
    Foam::label n_[3];                     // of this rank's session grid
    Foam::label nGrid_;                    // cells of this rank's session grid
    bool paired_;                          // every processor exchanges its own block
    bool talks_;                           // this rank holds a session (paired, or master)
    Foam::labelList touched_;              // grid cells of this rank's cells (sorted, unique)
    Foam::labelList local_;                // per mesh cell: index into touched_
    Foam::List<Foam::labelList> touchedAll_;  // master: every rank's touched_
    Foam::scalarField vGrid_;              // master: fluid volume per grid cell
    cpl_session* s_;
    Foam::scalar peerTimeout_, connectTimeout_;
    Foam::label nSteps_;

    [[noreturn]] void fail(const Foam::string& what) const
    {
        FatalErrorInFunction
            << "coupled run '" << run_.c_str() << "': " << what.c_str() << Foam::nl
            << "    coupling library: " << cplError().c_str()
            << Foam::exit(Foam::FatalError);
        ::abort();
    }

public:

    //- Map the mesh to the coupling grid and do the handshake; the protocol's step count
    //  starts at firstStep (0, or K of a restart from a time folder of step K).
    CoupledExchange(const Foam::fvMesh& mesh, const Foam::dictionary& cplDict, Foam::label firstStep)
    :
        mesh_(mesh),
        run_(cplDict.get<Foam::word>("run")),
        paired_(false),
        talks_(Foam::Pstream::master()),
        s_(nullptr),
        peerTimeout_(cplDict.lookupOrDefault<Foam::scalar>("peerTimeout", 3.0)),
        connectTimeout_(cplDict.lookupOrDefault<Foam::scalar>("connectTimeout", 120.0)),
        nSteps_(firstStep)
    {
        using namespace Foam;
        IOdictionary gridDict
        (
            IOobject("couplingGrid", mesh.time().system(), mesh, IOobject::MUST_READ, IOobject::NO_WRITE)
        );
        origin_ = gridDict.get<vector>("origin");
        dx_ = gridDict.get<scalar>("dx");
        const labelList cells(gridDict.get<labelList>("cells"));
        if (cells.size() != 3 || dx_ <= 0 || min(cells) < 1)
        {
            FatalIOErrorInFunction(gridDict)
                << "couplingGrid: need dx > 0 and cells (nx ny nz) >= 1" << exit(FatalIOError);
        }
        for (int d = 0; d < 3; ++d) n_[d] = cells[d];
        const vector gridOrigin(origin_);  // of the whole grid
        label lo[3] = {0, 0, 0};           // this rank's first layer of the whole grid
        if (gridDict.found("blocks"))
        {
            const jetbed::CouplingBlocks blocks(jetbed::readCouplingBlocks(gridDict.subDict("blocks"), n_));
            const label me = Pstream::myProcNo();
            if (!Pstream::parRun() || blocks.count() != Pstream::nProcs())
            {
                FatalIOErrorInFunction(gridDict)
                    << "couplingGrid blocks (" << blocks.count() << " boxes): need one box per processor ("
                    << Pstream::nProcs() << (Pstream::parRun() ? "" : ", serial run") << ")"
                    << exit(FatalIOError);
            }
            paired_ = true;
            talks_ = true;
            for (int d = 0; d < 3; ++d)
            {
                lo[d] = blocks.lo(me, d);
                n_[d] = blocks.hi(me, d) - blocks.lo(me, d);
                origin_[d] += lo[d]*dx_;
            }
        }
        nGrid_ = n_[0]*n_[1]*n_[2];

        // Centroid map and per-rank touched grid cells.
        const volVectorField& C = mesh.C();
        const scalarField& V = mesh.V();
        local_.setSize(mesh.nCells());
        Map<label> index;
        DynamicList<label> touched;
        label nOutside = 0;
        forAll(C, c)
        {
            label ijk[3];
            bool inside = true;
            for (int d = 0; d < 3; ++d)
            {
                // the layer in the whole grid's frame, then in this rank's block
                const scalar s = (C[c][d] - gridOrigin[d])/dx_;
                ijk[d] = label(std::floor(s)) - lo[d];
                if (ijk[d] < 0 || ijk[d] >= n_[d]) inside = false;
            }
            if (!inside) { ++nOutside; local_[c] = -1; continue; }
            const label g = ijk[0] + n_[0]*(ijk[1] + n_[1]*ijk[2]);
            auto it = index.cfind(g);
            if (it.found()) { local_[c] = *it; }
            else { local_[c] = touched.size(); index.insert(g, touched.size()); touched.append(g); }
        }
        reduce(nOutside, sumOp<label>());
        if (nOutside > 0)
        {
            FatalErrorInFunction
                << nOutside << " cell centroid(s) lie outside the coupling grid (system/couplingGrid)"
                << (paired_ ? " or outside their processor's block: decompose the case with"
                    " jetbedDecompose and decomposePar's manual method" : "")
                << exit(FatalError);
        }
        touched_.transfer(touched);
        scalarField vLocal(touched_.size(), 0.0);
        forAll(C, c) vLocal[local_[c]] += V[c];

        // Paired: each rank's own volumes; else the master gathers the touched lists and volumes.
        if (paired_)
        {
            vGrid_.setSize(nGrid_, 0.0);
            forAll(touched_, l) vGrid_[touched_[l]] += vLocal[l];
        }
        else if (Pstream::master())
        {
            touchedAll_.setSize(Pstream::nProcs());
            touchedAll_[0] = touched_;
            vGrid_.setSize(nGrid_, 0.0);
            forAll(touched_, l) vGrid_[touched_[l]] += vLocal[l];
            for (label proc = 1; proc < Pstream::nProcs(); ++proc)
            {
                IPstream from(Pstream::commsTypes::scheduled, proc);
                scalarField v;
                from >> touchedAll_[proc] >> v;
                const labelList& t = touchedAll_[proc];
                forAll(t, l) vGrid_[t[l]] += v[l];
            }
        }
        else
        {
            OPstream to(Pstream::commsTypes::scheduled, Pstream::masterNo());
            to << touched_ << vLocal;
        }

        label nTouchedTotal = touched_.size();
        reduce(nTouchedTotal, sumOp<label>());
        if (talks_)
        {
            const word name(paired_ ? run_ + "_r" + Foam::name(Pstream::myProcNo()) : run_);
            const scalar vCell = dx_*dx_*dx_;
            std::vector<double> frac(nGrid_);
            label nFluid = 0;
            scalar vSum = 0, worst = 0;
            for (label g = 0; g < nGrid_; ++g)
            {
                const scalar f = vGrid_[g]/vCell;
                worst = max(worst, f - 1);
                frac[g] = std::min<double>(f, 1.0);
                if (vGrid_[g] > 0) ++nFluid;
                vSum += vGrid_[g];
            }
            Pout<< "coupling: run " << name << ", grid " << n_[0] << " x " << n_[1] << " x " << n_[2]
                << " (" << nGrid_ << " cells, dx " << dx_ << " m), " << nFluid << " hold fluid, fluid volume "
                << vSum << " m^3, largest fraction excess " << worst
                << ", touched grid cells summed over ranks " << nTouchedTotal
                << (paired_ ? ", paired: this processor's own block, nothing gathered" : "") << endl;
            if (worst > 1e-6)
            {
                WarningInFunction << "a grid cell's fluid volume exceeds dx^3 by " << worst
                    << " (relative): the mesh is not aligned with the coupling grid" << endl;
            }
            const double origin[3] = {origin_.x(), origin_.y(), origin_.z()};
            const uint64_t counts[3] = {uint64_t(n_[0]), uint64_t(n_[1]), uint64_t(n_[2])};
            Pout<< "coupling: waiting for the DEM side of run " << name
                << " (connect timeout " << connectTimeout_ << " s)" << endl;
            {
                FpGuard g;
                s_ = cpl_fluid_connect
                (
                    name.c_str(), origin, dx_, counts, frac.data(), peerTimeout_, connectTimeout_
                );
            }
            if (!s_) fail("handshake with the DEM side failed");
            Pout<< "coupling: handshake done (protocol version "
                << label([]{ FpGuard g; return cpl_protocol_version(); }()) << ")" << endl;
        }
    }

    ~CoupledExchange()
    {
        if (s_) { FpGuard g; cpl_close(s_); s_ = nullptr; }
    }

    //- One exchange: send u_g, grad p at time t (fields of t) and the step dt, receive the
    //  particle fields for t + dt into eps, beta, betaUp. Returns false when the DEM side
    //  ended the run (SHUTDOWN) instead of answering.
    bool exchange
    (
        Foam::scalar t,
        Foam::scalar dt,
        const Foam::volVectorField& U,
        const Foam::volScalarField& p,
        Foam::volScalarField& eps,
        Foam::volScalarField& beta,
        Foam::volVectorField& betaUp
    )
    {
        using namespace Foam;
        const volVectorField gradp(fvc::grad(p));
        const scalarField& V = mesh_.V();
        const label nT = touched_.size();

        // Local volume-weighted sums over this rank's cells, 6 blocks of nT.
        scalarField sums(6*nT, 0.0);
        forAll(U, c)
        {
            const label l = local_[c];
            const scalar w = V[c];
            for (int d = 0; d < 3; ++d)
            {
                sums[d*nT + l] += w*U[c][d];
                sums[(3 + d)*nT + l] += w*gradp[c][d];
            }
        }

        label status = 1;      // 1 step, 0 shutdown by the DEM side
        scalarField mine(5*nT);
        if (talks_)
        {
            const uint64_t k = uint64_t(nSteps_);
            double* buf;
            { FpGuard g; buf = cpl_loan_step(s_, k, t, dt); }
            if (!buf) fail("loaning step " + Foam::name(nSteps_));
            const label n = nGrid_;
            std::fill(buf, buf + 6*n, 0.0);
            auto add = [&](const labelList& tl, const scalarField& v)
            {
                const label m = tl.size();
                for (int b = 0; b < 6; ++b)
                    forAll(tl, l) buf[b*n + tl[l]] += v[b*m + l];
            };
            add(touched_, sums);
            for (label proc = 1; !paired_ && proc < Pstream::nProcs(); ++proc)
            {
                IPstream from(Pstream::commsTypes::scheduled, proc);
                scalarField v;
                from >> v;
                add(touchedAll_[proc], v);
            }
            for (label g = 0; g < n; ++g)
            {
                const scalar vg = vGrid_[g];
                if (vg > 0)
                    for (int b = 0; b < 6; ++b) buf[b*n + g] /= vg;
            }
            int rc;
            { FpGuard g; rc = cpl_send_step(s_); }
            if (rc != 0) fail("sending step " + Foam::name(nSteps_));

            uint64_t kIn = 0;
            double tIn = 0, dtIn = 0;
            const double* f = nullptr;
            { FpGuard g; rc = cpl_receive(s_, &kIn, &tIn, &dtIn, &f); }
            if (rc < 0) fail("receiving the particle fields of step " + Foam::name(nSteps_));
            if (rc == 0)
            {
                status = 0;
                Info<< "coupling: the DEM side ended the run (SHUTDOWN) after step " << label(kIn) << endl;
            }
            else
            {
                if (kIn != k || std::abs(dtIn - dt) > 1e-12*dt || std::abs(tIn - (t + dt)) > 1e-9*max(dt, t))
                {
                    const string msg
                    (
                        "DEM answered step " + Foam::name(label(kIn)) + " t = " + Foam::name(tIn)
                      + " dt = " + Foam::name(dtIn) + ", expected step " + Foam::name(nSteps_)
                      + " t = " + Foam::name(t + dt) + " dt = " + Foam::name(dt)
                    );
                    { FpGuard g; cpl_release(s_); }
                    fail(msg);
                }
                auto pick = [&](const labelList& tl, scalarField& out)
                {
                    const label m = tl.size();
                    out.setSize(5*m);
                    for (int b = 0; b < 5; ++b)
                        forAll(tl, l) out[b*m + l] = f[b*n + tl[l]];
                };
                for (label proc = 1; !paired_ && proc < Pstream::nProcs(); ++proc)
                {
                    scalarField v;
                    pick(touchedAll_[proc], v);
                    OPstream to(Pstream::commsTypes::scheduled, proc);
                    to << status << v;
                }
                pick(touched_, mine);
                { FpGuard g; cpl_release(s_); }
            }
            if (status == 0)
            {
                for (label proc = 1; !paired_ && proc < Pstream::nProcs(); ++proc)
                {
                    OPstream to(Pstream::commsTypes::scheduled, proc);
                    to << status << scalarField();
                }
            }
        }
        else
        {
            {
                OPstream to(Pstream::commsTypes::scheduled, Pstream::masterNo());
                to << sums;
            }
            IPstream from(Pstream::commsTypes::scheduled, Pstream::masterNo());
            from >> status >> mine;
        }

        if (paired_)
        {
            // every DEM rank ends the run at the same step
            label first = status, last = status;
            reduce(first, minOp<label>());
            reduce(last, maxOp<label>());
            if (first != last)
            {
                FatalErrorInFunction
                    << "coupled run '" << run_ << "', step " << nSteps_ << ": some DEM ranks "
                    << "ended the run (SHUTDOWN), others answered the step" << exit(FatalError);
            }
        }
        if (status == 0) return false;

        // Scatter to the cells, checking the values the fluid relies on.
        scalarField& e = eps.primitiveFieldRef();
        scalarField& b = beta.primitiveFieldRef();
        vectorField& bu = betaUp.primitiveFieldRef();
        label bad = 0;
        forAll(e, c)
        {
            const label l = local_[c];
            e[c] = mine[l];
            b[c] = mine[nT + l];
            bu[c] = vector(mine[2*nT + l], mine[3*nT + l], mine[4*nT + l]);
            if (!(e[c] > 0 && e[c] <= 1 + 1e-12 && b[c] >= 0)) ++bad;
        }
        reduce(bad, sumOp<label>());
        if (bad)
        {
            FatalErrorInFunction
                << "coupled run '" << run_ << "', step " << nSteps_ << ": " << bad
                << " cell(s) got eps_g outside (0, 1] or beta < 0 from the DEM side"
                << exit(FatalError);
        }
        ++nSteps_;
        return true;
    }

    //- SHUTDOWN at the end time (the fluid leads).
    void shutdown()
    {
        if (!s_) return;
        int rc;
        { FpGuard g; rc = cpl_shutdown(s_); }
        if (rc != 0) fail("SHUTDOWN after step " + Foam::name(nSteps_ - 1));
        { FpGuard g; cpl_close(s_); }
        s_ = nullptr;
        Foam::Pout<< "coupling: run " << run_ << " shut down after " << nSteps_ << " steps" << Foam::endl;
    }

    Foam::label nSteps() const { return nSteps_; }
};

} // namespace
