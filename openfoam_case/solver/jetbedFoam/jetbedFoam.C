/*---------------------------------------------------------------------------*\
Application
    jetbedFoam

Description
    Volume-averaged incompressible gas solver for CFD-DEM (Model A, docs/design.md, "Gas"),
    PIMPLE pressure-velocity coupling, written for this project against OpenFOAM v1912's API.

    With eps = eps_g, U the interstitial gas velocity, p the pressure (Pa), rho and nu the gas
    density and kinematic viscosity, beta the drag coefficient sum (kg/m^3/s) and
    beta_up = beta*u_p (kg/m^2/s^2), both per unit cell volume:

        d(eps U)/dt + div(phi U) - div(eps nu grad U) - div(eps nu dev2(T(grad U)))
            = -eps grad(p)/rho + eps g + (beta_up - beta U)/rho              (momentum / rho)
        d(eps)/dt + div(phi) = 0,     phi = (eps U)_f . S_f                  (continuity)

    The drag is semi-implicit: beta/rho enters the matrix diagonal (fvm::Sp), beta_up/rho is
    an explicit source. The pressure equation follows from continuity with
    U = HbyA - rAU eps grad(p)/rho:

        div( eps_f^2 rAU_f / rho  grad p ) = div(phiHbyA) + d(eps)/dt,
        phiHbyA = eps_f (HbyA)_f . S_f

    so the d(eps)/dt term of the particle phase is a volume source in the pressure equation.

    Fields: U, p, eps_g, beta, beta_up (0/), constant/transportProperties (rho, nu),
    constant/g, constant/couplingProperties:
        exchange      none;            // none: eps_g, beta, beta_up stay as read (fixed bed)
                                       // uniformRate: eps_g += epsRate*dt each step (checks d(eps)/dt)
                                       // coupled: exchange with the DEM side of run `run`
        run           NAME;            // coupled only; peerTimeout (3 s), connectTimeout (120 s)
        superficialInlets { inlet (0 0.54 0); }   // U_b = U_s / eps_b set every step

    The exchange with the DEM side (coupling library's C ABI) goes in exchangeWithParticles()
    below: the floating-point environment is saved before and restored after that call,
    because OpenFOAM enables FP traps that must not fire inside the Rust library.
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "pimpleControl.H"
#include "fixedFluxPressureFvPatchScalarField.H"
#include <cfenv>
#include "coupledExchange.H"

namespace
{

//- Where the coupling exchange goes. Called once per fluid step, before the momentum
//  predictor, with the step dt the fluid is about to take. With `exchange none` it leaves
//  the particle fields as read; the coupled mode is added when coupling/'s C ABI exists.
void exchangeWithParticles
(
    const Foam::word& mode,
    Foam::scalar epsRate,
    Foam::volScalarField& eps,
    Foam::volScalarField& beta,
    Foam::volVectorField& betaUp,
    const Foam::volVectorField& U,
    const Foam::volScalarField& p,
    Foam::scalar t,
    Foam::scalar dt
)
{
    std::fenv_t foamEnv;
    // Save OpenFOAM's FP environment (with its traps) and clear the traps for the foreign call.
    std::feholdexcept(&foamEnv);

    if (mode == "none")
    {
        // Fixed particle phase: nothing to receive.
    }
    else if (mode == "uniformRate")
    {
        // Prescribed particle phase for checking the d(eps)/dt term: eps_g changes at a
        // uniform rate (constant/couplingProperties epsRate, 1/s), everything else fixed.
        eps.primitiveFieldRef() += epsRate*dt;
        if (Foam::gMin(eps.primitiveField()) <= 0 || Foam::gMax(eps.primitiveField()) > 1)
        {
            FatalErrorInFunction
                << "uniformRate: eps_g left (0, 1] at t = " << t << Foam::exit(Foam::FatalError);
        }
    }

    // Restore OpenFOAM's environment (traps back on); exceptions raised inside are dropped.
    std::fesetenv(&foamEnv);
    (void)eps; (void)beta; (void)betaUp; (void)U; (void)p; (void)t; (void)dt;
}

} // namespace


int main(int argc, char *argv[])
{
    argList::addNote("Volume-averaged incompressible PIMPLE gas solver for CFD-DEM (Model A).");
    #include "postProcess.H"
    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"

    pimpleControl pimple(mesh);

    #include "createFields.H"

    bool adjustTimeStep = false;
    scalar maxCo = 1;
    scalar maxDeltaT = GREAT;
    #include "readTimeControls.H"

    // Coupled mode: map the mesh to the coupling grid and do the handshake before the loop.
    // Restart: a start time written by a coupled run holds uniform/couplingStep (fluid step K,
    // exact time and deltaT); restore those and continue the step count at K. controlDict
    // checkpointEvery (fluid steps, 0 = off) adds a time folder every that many steps.
    autoPtr<CoupledExchange> coupled;
    const label checkpointEvery
    (
        runTime.controlDict().lookupOrDefault<label>("checkpointEvery", 0)
    );
    DynamicList<word> checkpointOnly;   // time folders written only as restart points
    if (exchangeMode == "coupled")
    {
        label firstStep = 0;
        CouplingStepRecord rec;
        if (readCouplingStep(runTime, rec))
        {
            if (std::abs(rec.time - runTime.value()) > 1e-9*max(rec.deltaT, mag(rec.time)))
            {
                FatalErrorInFunction
                    << couplingStepPath(runTime) << " records time " << rec.time
                    << ", its folder is time " << runTime.value() << exit(FatalError);
            }
            firstStep = rec.step;
            runTime.setTime(rec.time, runTime.timeIndex());
            runTime.setDeltaT(rec.deltaT, false);
            // The old-time fields an uninterrupted run carries into step K (eps_g for
            // d(eps)/dt, U and phi for ddt and ddtCorr) are the step K-1 values just read;
            // create them now, before the step modifies eps and U's inlet values (created
            // lazily later they would copy the modified fields: d(eps)/dt = 0 in step K).
            eps.oldTime();
            U.oldTime();
            phi.oldTime();
            Info<< "coupling: restart at fluid step " << firstStep << ", t = " << rec.time
                << " s, deltaT = " << rec.deltaT << " s" << endl;
        }
        else if (runTime.value() > 0)
        {
            FatalErrorInFunction
                << "start time " << runTime.timeName() << " has no uniform/couplingStep"
                << " (" << couplingStepPath(runTime) << "): it was not written by a coupled run,"
                << " so the fluid step to resume at is unknown; start from 0 or from a time"
                << " folder of a coupled run (scripts/run_coupled.sh picks one)" << exit(FatalError);
        }
        coupled.reset(new CoupledExchange(mesh, couplingProperties, firstStep));
    }
    bool endedByDem = false;
    // couplingProperties maxSteps K (> 0): stop after K steps of this run, writing the fields
    // of the last one (scripts/run_coupled.sh --steps K, a benchmark of a scene's start).
    const label maxSteps
    (
        couplingProperties.lookupOrDefault<label>("maxSteps", 0)
    );
    if (maxSteps < 0)
    {
        FatalIOErrorInFunction(couplingProperties)
            << "maxSteps " << maxSteps << ": allowed 0 (run to endTime) or a step count >= 1"
            << exit(FatalIOError);
    }
    label stepsThisRun = 0;

    Info<< "\nStarting time loop\n" << endl;

    while (runTime.run())
    {
        #include "readTimeControls.H"

        // Courant number of the interstitial velocity: |phi| / eps_f per face.
        scalar CoNum = 0;
        {
            const scalarField sumPhi
            (
                fvc::surfaceSum(mag(phi)/max(epsf, SMALL))().primitiveField()
            );
            CoNum = 0.5*gMax(sumPhi/mesh.V().field())*runTime.deltaTValue();
            Info<< "Courant Number max: " << CoNum << endl;
        }
        #include "setDeltaT.H"

        const scalar tOld = runTime.value();
        runTime++;
        Info<< "Time = " << runTime.timeName() << nl << endl;

        eps.storeOldTime();
        if (coupled.valid())
        {
            // Protocol STEP: u_g, grad p of t_k and dt_f out; eps_g, beta, beta*u_p of
            // t_k + dt_f back (fields of the step's end, drag implicit in U below).
            const bool first = coupled->nSteps() == 0;
            if (!coupled->exchange(tOld, runTime.deltaTValue(), U, p, eps, beta, betaUp))
            {
                endedByDem = true;
                break;
            }
            // The 0/ voidage is a placeholder before the first deposit: start d(eps)/dt
            // from the DEM's first field instead of a jump from it.
            if (first)
            {
                eps.oldTime().primitiveFieldRef() = eps.primitiveField();
            }
        }
        else
        {
            exchangeWithParticles
            (
                exchangeMode, epsRate, eps, beta, betaUp, U, p,
                runTime.value(), runTime.deltaTValue()
            );
        }
        eps.correctBoundaryConditions();
        epsf = fvc::interpolate(eps);

        // Uniform superficial inflow: interstitial U_b = U_s / eps_b.
        forAll(superficialPatches, i)
        {
            const label patchi = superficialPatches[i];
            const scalarField epsb(max(eps.boundaryField()[patchi], SMALL));
            const vector Us(superficialVelocity[i].value(runTime.value()));
            U.boundaryFieldRef()[patchi] == vectorField(epsb.size(), Us)/epsb;
        }

        while (pimple.loop())
        {
            #include "UEqn.H"
            while (pimple.correct())
            {
                #include "pEqn.H"
            }
        }

        runTime.write();
        if (coupled.valid())
        {
            // A restart point at every checkpointEvery-th step and in every written folder.
            if
            (
                checkpointEvery > 0 && coupled->nSteps() % checkpointEvery == 0
             && !runTime.writeTime()
            )
            {
                // A checkpoint-only folder: the two latest are kept while running (a kill
                // can land between the two sides' checkpoint writes), none at a clean end.
                runTime.writeNow();
                checkpointOnly.append(runTime.timeName());
                if (checkpointOnly.size() > 2)
                {
                    rmDir(runTime.path()/checkpointOnly[0]);
                    for (label i = 1; i < checkpointOnly.size(); ++i) checkpointOnly[i-1] = checkpointOnly[i];
                    checkpointOnly.setSize(checkpointOnly.size() - 1);
                }
            }
            if (runTime.writeTime())
            {
                writeCouplingStep(runTime, coupled->nSteps());
            }
        }
        runTime.printExecutionTime(Info);
        if (maxSteps > 0 && ++stepsThisRun >= maxSteps)
        {
            // end time := now: the loop ends at runTime.run(), which also runs the function
            // objects (monitors) of this last step
            const bool written = runTime.writeTime();
            runTime.writeAndEnd();
            if (coupled.valid() && !written)
            {
                writeCouplingStep(runTime, coupled->nSteps());
            }
            Info<< "maxSteps " << maxSteps << " reached at time " << runTime.timeName()
                << nl << endl;
        }
    }

    if (coupled.valid() && !endedByDem)
    {
        // The run is complete: its checkpoint-only folders are not needed for a restart, and
        // the time folders left are those of writeInterval (and the end time).
        forAll(checkpointOnly, i)
        {
            if (checkpointOnly[i] != runTime.timeName())
            {
                rmDir(runTime.path()/checkpointOnly[i]);
            }
        }
        coupled->shutdown();
    }

    Info<< "End\n" << endl;
    return 0;
}
