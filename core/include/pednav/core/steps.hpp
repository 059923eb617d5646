// Step detection and classification, the PNS way (pns-method.md §2-9).
//
// A streaming detector: push acceleration samples one at a time at a fixed
// rate (update()), collect each step once it is final (takeSteps()). A step is
// final after at most its two successors are known plus a short merge wait,
// so it is never more than 4 steps late (§8). detectSteps() runs the same
// detector over a whole recording (resampled to a uniform rate when needed),
// so batch and streaming give identical steps.
//
// Every threshold is a field of StepSettings, in seconds, hertz or m/s²,
// documented in docs/settings.md; nothing depends on the sample count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "pednav/core/filters.hpp"
#include "pednav/core/recording.hpp"
#include "pednav/core/resample.hpp"
#include "pednav/core/walking_frame.hpp"

namespace pednav {

/// All settings of the step pipeline. Defaults follow pns-method.md; those
/// marked (default) there are PedNav choices, tunable.
struct StepSettings {
    // §3 pre-processing
    double lowPassCutoff_hz = 4.0;  ///< Butterworth cut-off (published: 4 Hz)
    int lowPassOrder = 3;           ///< Butterworth order (published: 3)
    double gravityCutoff_hz = 0.1;  ///< slow low-pass giving gravity and the vertical (§2 default)

    // §2 frames
    Mounting mounting = Mounting::PlusX;  ///< frontal sensor axis; Auto: learnt (§2 default +x)
    double autoMountingLearn_s =
        20.0;  ///< Auto: walking time over which the axis is learnt, then frozen
    double nominalStepFrequency_hz = 1.8;  ///< Auto: weight of the quadrature covariance
    double autoMountingUpdate_s =
        0.25;  ///< Auto: how often the learnt axis is refreshed while learning
    /// (addition) Auto: when the learnt axis moves by more than autoMountingReplayAngle_deg
    /// while the detector still holds every sample since the start (the first seconds of a
    /// recording: standing noise, then the first strides, tip the axis and its sign), the
    /// samples are projected on the new axis and the detection runs again over them; steps
    /// already given out are kept. Only for a walk that starts at least one time constant
    /// of the gravity low-pass (1 / (2π gravityCutoff_hz), 1.6 s) after the first sample:
    /// before that the vertical is not settled. Without it the first steps of a walk mix
    /// samples of several axes and the bout-edge rules see types that disagree.
    bool autoMountingReplay = true;
    double autoMountingReplayAngle_deg = 10.0;  ///< autoMountingReplay: axis change [°]
    /// (addition) checkMounting(): a configured mounting (not Auto) whose frontal axis lies
    /// farther than this from the one the walk itself shows (learnt as Auto learns it, on
    /// the horizontal plane) is reported as a likely wrong mounting: its steps would be
    /// typed sideways or backward. 180: never [°]
    double mountingCheckAngle_deg = 45.0;

    // §5 detection
    double verticalHysteresisFraction =
        0.2;  ///< mean-crossing hysteresis, fraction of the recent mean |vertical|
    double verticalHysteresisMin_ms2 =
        0.15;  ///< floor of that hysteresis [m/s²]: below it, no step (standing)
    /// (addition) A vertical window (§5: the vertical above its mean until it falls below
    /// minus the hysteresis) that lasts missedCrossingMinWindow..missedCrossingMaxWindow × the
    /// typical step duration and holds two humps above the hysteresis one typical step apart
    /// (± missedCrossingSpacingTolerance of it, and at least minStepDuration_s), with a dip
    /// between them below this × the smaller hump, is two steps whose mean crossing the
    /// hysteresis missed: the vertical's mean shifts for a moment when the unit tilts or the
    /// walker sets off again. The window is split at the dip. A window is normally about half
    /// a step long. 0: off (docs/validation.md, "A missed mean crossing")
    double missedCrossingDipFraction = 0.25;
    double missedCrossingMinWindow = 1.2;         ///< × the typical step duration (see above)
    double missedCrossingMaxWindow = 2.0;         ///< × the typical step duration (see above)
    double missedCrossingSpacingTolerance = 0.4;  ///< fraction of the typical step duration
    double amplitudeMemory_s = 1.0;  ///< time constant of the recent-amplitude trackers [s]
    double lateralWindow_s =
        0.9;  ///< centred sliding-minimum window (typical lateral step duration)
    double minStepDuration_s = 0.25;  ///< shorter steps are degenerate (§8) [s]
    double maxStepDuration_s = 2.0;   ///< longer "steps" are pauses, discarded [s]
    /// (addition) frontal: a step longer (heel strike to heel strike) than this × the median
    /// duration of the recent frontal candidates spans a pause or a turn on the spot, not a
    /// step; 0: off
    double maxStepDurationFactor = 2.5;
    /// Step start at the vertical peak of its mean-crossing window (the heel
    /// strike) instead of the published frontal minimum (§5). PedNav addition:
    /// the frontal minimum wanders on a swinging unit; see docs/validation.md.
    bool verticalPeakAnchor = true;
    /// Classify frontal steps by the phase lead of the frontal fundamental over
    /// the vertical one (step frequency, one step window) instead of the timing
    /// of the two single maxima (§6). Same rule, less sensitive to noise. When
    /// off and verticalPeakAnchor is on, the window between the two vertical
    /// peaks is used instead (frontal maximum nearer the closing peak: forward).
    bool phaseClassification = true;
    /// Emit the step that starts at the last boundary of a walking bout (no
    /// next boundary within maxStepDuration_s); its end is start + the recent
    /// median step duration.
    bool closeBoutSteps = true;
    /// (addition) closeBoutSteps: the boundary a bout ends on can be the end of its last
    /// step (a walker who stops dead) or the start of a last, closing step (the trailing
    /// foot brought alongside). The closing step is emitted only when the filtered frontal
    /// acceleration still varies by at least this over the second half of its window; below
    /// it the trunk stands still. 0: always emitted [m/s²]
    double closingMinMotion_ms2 = 0.2;
    /// (addition) The first boundary of a bout is the start of its first step for a forward
    /// walker (the heel strike), but the end of it for a backward one (a backward step's
    /// vertical peak comes late in the step), so a backward bout lost its first step. A step
    /// ending at that boundary, one typical duration long, is emitted when the filtered
    /// frontal acceleration varies by at least this over the first half of its window and
    /// the bout's next two frontal steps agree on backward (or on forward: openingForward);
    /// 0: off [m/s²]
    double openingMinMotion_ms2 = 0.2;
    /// (addition) The same opening step in a bout whose next two frontal steps agree on
    /// forward: a forward walker whose first boundary is the end of its first step (the
    /// vertical peak late, as a backward walker's; the frontal axis reversed makes one). Kept
    /// only when its vertical range is at least openingForwardMinVerticalFraction × the mean
    /// of the next two steps': the trunk's weight shift before a first heel strike moves the
    /// frontal axis but lifts no foot (IPOL: 0.3 of its steps' vertical range).
    bool openingForward = true;
    double openingForwardMinVerticalFraction = 0.6;  ///< [fraction of the next steps' range]
    /// phaseClassification with verticalPeakAnchor: the phase is measured over
    /// the last 1 or 2 steps (the stride ending with the step), 2 by default:
    /// the stride cancels the left/right asymmetry of a walker's steps.
    int classificationSteps = 2;
    double defaultStepDuration_s = 0.55;  ///< bout-final step duration before any history [s]
    int durationMemory_steps = 8;  ///< frontal step durations whose median is the typical duration
    /// Frontal axis: the mounting axis (or the learnt one) must keep at least
    /// this share of its length in the horizontal plane, else the most
    /// horizontal sensor axis is used (§2; default 0.2, i.e. tilted < 78°).
    double frontalHorizontalMin = 0.2;

    // §7 double detections
    double areaDensityFactor =
        0.25;  ///< frontal: keep when density >= factor × recent mean density
    double areaDensityMin_ms2 = 0.05;  ///< frontal: absolute floor of the area density [m/s²]
    /// frontal: a step below the area-density threshold loses every overlap
    /// with a lateral candidate but stays a step when alone (PedNav reading of
    /// §7: the test removes double detections). false: dropped outright.
    bool areaDensityOnlyInOverlaps = true;
    double areaDensityMemory_steps = 8;  ///< frontal: steps averaged into the recent density
    double lateralMinRange_ms2 = 0.6;    ///< lateral: minimum lateral range of a step [m/s²]
    /// (addition) lateral: a candidate longer than this × lateralWindow_s is not a sidestep
    /// (lateral steps are regular in duration, §5: two minima that far apart are the trunk's
    /// sway between other steps); 0: off
    double lateralMaxDurationFactor = 1.3;
    double lateralMaxFrontalRatio =
        0.8;  ///< lateral: drop when frontal range > ratio × lateral range
    double lateralMaxVerticalRatio =
        2.5;  ///< lateral: drop when vertical range > ratio × lateral range
    double lateralCentralHalfWidth =
        0.1;  ///< lateral: drop when the maximum lies within 0.5 ± this (three lobes)
    /// (addition, with a gyro) lateral: drop a candidate during which the trunk turns faster
    /// than this (mean vertical angular rate over it): in a turn the trunk's sway and the
    /// turn itself shape the lateral signal, and people do not sidestep while turning fast.
    /// 0: off [°/s]
    double lateralMaxTurnRate_dps = 45.0;
    /// (addition) lateralMaxTurnRate_dps also holds over each consecutive part of about
    /// this length of the candidate (a sidestep found beside the pivot of a U-turn turns
    /// slowly on average, fast over a third of it); 0: the whole candidate only [s]
    double lateralTurnRateWindow_s = 0.3;
    /// (addition) A lateral candidate that continues a lateral bout (it starts where the
    /// last kept lateral step ended) is kept despite a central maximum, with the bout's type.
    bool lateralBoutContinuation = true;
    /// (addition) Steps to the right have their own lateral lane: they run between two
    /// minima of −l (a right step is the mirror image of a left one, so it starts at a
    /// lateral maximum), and the lane of l keeps only steps to the left; mirroring the
    /// lateral axis swaps the lanes (§6). false: one lane, between the minima of l, both
    /// sides by the §6 slopes (published).
    bool lateralMirrorLane = true;
    /// lateralBoutContinuation only for a clearly lateral step: frontal range at most this ×
    /// lateral range (the trunk's sway in forward walking stays out).
    double lateralContinuationMaxFrontalRatio = 0.5;
    /// (addition) When the lateral minimum after a lateral bout's last kept step comes too
    /// late (beyond lateralMaxDurationFactor or maxStepDuration_s: the walk that follows
    /// sways lower within half a window of that step's end), the lowest local minimum in
    /// [0.7, 1.3] × lateralWindow_s after the step's start ends it; the step keeps the bout's
    /// type when it is clearly lateral (lateralContinuationMaxFrontalRatio).
    bool lateralBoutEndSearch = true;
    /// (addition) A bout's first sidestep straight out of a walk: its starting minimum is
    /// hidden in the sliding window by the lower sway minimum of the walk before it, so the
    /// bout's first candidate runs from that sway minimum and is not a sidestep (too long,
    /// or failing the §7 range tests). Then the lowest local minimum in
    /// [0.5, lateralMaxDurationFactor] × lateralWindow_s before the candidate's end starts
    /// the bout's first step, if that step is clearly lateral
    /// (lateralContinuationMaxFrontalRatio), passes the three-lobe and turn tests, follows
    /// a frontal step (one that does not overlap it ends within half a window of its start)
    /// and is large enough (lateralOpeningMinRangeRatio). Without lateralMaxDurationFactor
    /// (0) the search reaches 1.3 windows.
    bool lateralBoutStartSearch = true;
    /// (addition) A lateral candidate that would open a bout (it does not start where the
    /// last kept lateral step ended) is kept only when the filtered lateral acceleration
    /// varies by at least this over its first half: one that starts in stillness runs from
    /// a noise minimum of the standing walker to the first push. 0: off [m/s²]
    double lateralOpeningMinMotion_ms2 = 0.2;
    /// lateralBoutStartSearch: the found step needs a lateral range of at least this × the
    /// mean frontal range of the frontal steps before it (final or pending, ending at most
    /// half a window after its start, not overlapping it)
    double lateralOpeningMinRangeRatio = 1.0;
    /// (addition) lateralBoutStartSearch: a found first step below lateralOpeningMinRangeRatio
    /// (but at least lateralOpeningConfirmRangeRatio × those frontal steps) that passes every
    /// other test is kept when the lane's next candidate starts at its end and is kept as the
    /// bout's continuation: the second sidestep confirms the first. A walker who stops after
    /// a walk has no second one.
    bool lateralOpeningConfirm = true;
    double lateralOpeningConfirmRangeRatio = 0.5;  ///< lateralOpeningConfirm: its floor
    double overlapFraction =
        0.5;  ///< merge: two steps overlap when they share this fraction of the shorter
    double mergeWait_s = 0.7;  ///< merge: how long after its end a step may still be challenged [s]

    // §8 corrections
    double degenerateDurationFraction =
        0.5;  ///< degenerate: shorter than this × same-axis neighbours' median
    /// degenerate: own-axis range below this × the mean of the neighbours on its axis (§8);
    /// a turning frontal step (turningStepRate_dps) is exempt
    double degenerateAmplitudeFraction = 0.25;
    /// (addition) ... but a frontal step whose vertical range is at least this × its
    /// neighbours' mean vertical range is not degenerate by its amplitude: its centre of
    /// gravity rose and fell like a step's (the first step from standing, a pivot, where
    /// the trunk hardly moves forward). 0: the frontal range alone decides (with
    /// turningStepRate_dps 0 too: the published test)
    double degenerateVerticalKeepFraction = 0.5;
    /// degenerate: merged into a neighbour only when the gap to it is below
    /// this × the median duration of its neighbours on its axis (§8; default 0.5)
    double degenerateMergeGapFraction = 0.5;
    /// (addition) degenerate: the last frontal step of a bout (nothing, a pause or a lateral
    /// step follows it) whose vertical range is below this × the median of its neighbours'
    /// (within degenerateNeighbourhood_s): the trunk braking or swaying as the walker comes
    /// to rest, with no rise and fall of the centre of gravity; dropped, never merged. 0: off
    double closingMinVerticalFraction = 0.2;
    /// (addition) A step at a walk's edge (no other step within maxStepDuration_s before it,
    /// or none after it but one candidate that boutEndPastRest reads as the walker at rest,
    /// followed by nothing or a pause) during which the unit's tilt changes by more than this
    /// is the unit being handled (put into a pouch, a pocket or an armband, taken out, set down),
    /// not a step of the walker: dropped; so is a step that directly follows a dropped one (no
    /// pause, no kept step between) and ends the walk (the rest of that handling). The tilt
    /// change is StepEvidence::tiltChange_deg. At a walk's edge a trunk-worn unit tilted by
    /// 11.7° at most, a phone in a neck pouch by 16.4°, in an armband by 17.0°; handling by
    /// 27-58° (docs/validation.md, "A unit being handled"). 0: off [°]
    double handlingTiltChange_deg = 20.0;
    /// (addition) handTurnedWarning(): a recording in which half of the 1 s mean specific
    /// forces lie farther than this from their mean direction, and whose attitude changed by
    /// more than handTurnedChange_deg from one second to the next at least a tenth of the
    /// time (and at least 3 times), was turned by hand (a calibration rotation), not worn: its
    /// "steps" are not a walker's, which the operator is told. Measured (docs/validation.md,
    /// "Recordings that are not a worn walk"): worn units 1.0-8.6° (trunk, neck pouch, armband,
    /// feet), the hand-turned rotations 30.8-58.2°, a flat turn about the vertical 2.9° (not told).
    /// 0: off [°]
    double handTurnedMedianTilt_deg = 20.0;
    /// (addition) handTurnedWarning(): a tenth of the attitude changes between consecutive
    /// 1 s mean specific forces, and at least 3, must exceed this too, so that a unit worn for
    /// a walk and then left lying in another attitude for as long is not taken for a
    /// hand-turned one; 0: any change counts. Measured: worn units 2.5-9.1° (trunk, neck pouch,
    /// armband; feet 13.9-17.6°), the hand-turned rotations 45.4-77.5° [°]
    double handTurnedChange_deg = 20.0;
    double degenerateVerticalFraction =
        0.0;  ///< degenerate: vertical range below this × neighbours' median (addition; 0: off,
              ///< measured to lose turn steps)
    /// degenerate (addition): a frontal step below the §7 area-density threshold and shorter
    /// than this × its same-axis neighbours' median duration is half of a step (a slow or stopping
    /// walker's vertical signal crosses its mean twice per step). 0: off.
    double degenerateLowDensityFraction = 0.7;
    double degenerateNeighbourhood_s =
        3.0;                     ///< neighbours farther than this do not count in that median [s]
    bool typeCorrection = true;  ///< re-check a step whose type differs from its 4 neighbours
    bool edgeTypeCorrection =
        true;  ///< (addition) same check from the 2 next neighbours after a pause
    /// (addition) Gait initiation and termination: the first frontal step after a pause or
    /// a lateral step, and the last before one, take the type of the two frontal steps
    /// beside them in the bout when those agree. Starting and stopping steps have the
    /// frontal shape and phase of the opposite direction (the trunk is accelerated from,
    /// or braked to, rest), so their own evidence is not asked (docs/validation.md).
    bool boutEdgeTypes = true;
    /// (addition) Gait initiation: a lateral step that is the first or second step of a walk
    /// (after a pause or at the start of the recording) and is followed by two frontal steps
    /// that agree on forward is the first step of that walk, found on the lateral axis
    /// because the centre of gravity shifts over the stance leg before it: typed forward
    /// (IPOL's first steps from standing at L5; docs/validation.md). A sidestep bout has two
    /// sidesteps or more, so its first step is not followed by frontal steps. The other
    /// order too: a walk's first frontal step followed by such a lateral step takes the type
    /// of the two frontal steps after that one, and waits for them (at most four pending
    /// steps, four median step durations + mergeWait_s).
    bool gaitInitiationForward = true;
    /// boutEdgeTypes: how many frontal steps at each end of a bout it may retype (1 or 2).
    /// With 2, the first two take the type of the 3rd and 4th when those agree, the last two
    /// that of the two before them (a start or a stop can take two steps). The first step
    /// waits for the 3rd and 4th (or the bout's end): three further steps, within §8's bound.
    int boutEdgeSteps = 2;
    /// (addition) phaseClassification: a frontal step whose phase lies within this of a
    /// forward/backward boundary (0° or ±180°) is ambiguous; its type is then the sign of
    /// Σ sin(phase) over itself and the frontal steps beside it in the bout (two before,
    /// two after), so each step votes with the weight of its own certainty. 0: off [°].
    double phaseVoteAmbiguity_deg = 30.0;
    /// (addition, with phaseVoteAmbiguity_deg) A direction change: an ambiguous step of one
    /// sign after a step of that sign, followed by an ambiguous step of the other sign and
    /// then a clear one of that sign (the phase turned through the boundary over two
    /// strides), takes the sign of the steps after it: the stride that ends with it still
    /// holds the step before the change, the next stride holds it with the new direction.
    /// The same holds at 0° and at ±180°, so reversing the frontal axis keeps it.
    bool phaseVoteTransition = true;
    /// (addition, with phaseVoteAmbiguity_deg) The first step of a new direction: an
    /// ambiguous step after a clear step of one sign and before two clear steps of the other
    /// takes their sign. A trunk that leans into its acceleration, as IPOL's lower back does
    /// at its starts and stops, hides the speed change from its frontal axis, and the step
    /// whose stride still holds the old direction's swing is then the first one of the new
    /// direction (docs/validation.md, "Does the trunk lean into its acceleration?"). Checked
    /// before phaseVoteTransition; time order only, so reversing the frontal axis keeps it.
    bool phaseVoteNewDirection = true;
    /// (addition) With a gyro: a frontal step during which the trunk turns faster than this
    /// (the mean vertical angular rate over the step) is forward, and no vote or check
    /// retypes it. In a turn on the spot or a sharp corner the trunk's rotation shapes the
    /// frontal acceleration, and the §6 phase often says backward; people walk backward in
    /// straight lines. Such a step is also exempt from the §8 amplitude test
    /// (degenerateAmplitudeFraction): in a pivot the trunk turns more than it moves forward.
    /// 0: off [°/s]
    double turningStepRate_dps = 45.0;
    /// (addition, with a gyro) A turning frontal step (turningStepRate_dps) whose area density
    /// is below this × the §7 threshold is the pivot of a turn on the spot: the trunk turns in
    /// double support and its vertical signal peaks at the toe-off, not at a heel strike
    /// (IPOL's U-turns). It joins the next step when that one is frontal and touches it
    /// (gap below degenerateMergeGapFraction × the pivot's duration); otherwise it stays a
    /// step. Needs areaDensityOnlyInOverlaps (without it, low-density frontal candidates are
    /// dropped before). 0: off.
    double pivotDensityFraction = 0.4;

    // §9 length
    double walkerHeight_m = 1.75;      ///< used when lengthK is 0
    double lengthHeightFactor = 0.27;  ///< K = factor × height when lengthK is 0 [m/(m/s²)^¼ per m]
    double lengthK = 0.0;  ///< calibrated K of L = K·(a_max − a_min)^¼; 0: from the height
    double backwardLengthFactor = 0.7;  ///< backward steps: L × factor
    double lateralLengthFactor = 0.6;   ///< lateral steps: L × factor
    /// (addition) the first and the last frontal step of a bout: L × factor. Starting and
    /// stopping take the body from rest to walking speed and back within a step, so those
    /// steps cover less ground than their vertical swing says; 1: off
    double boutEdgeLengthFactor = 0.6;
    /// (addition, with a gyro) a step during which the trunk turns by Δψ (the net vertical
    /// rotation from its start to its end, capped at 90°) covers L × max(turnLengthMinFactor,
    /// cos Δψ): in a
    /// turn on the spot the body rotates more than it moves (IPOL 1-1's feet: the U-turn's
    /// steps 0.41, 0.27 and 0.14 m where the vertical range gave 0.64, 0.45 and 0.58 m). The
    /// pelvis's yaw of a straight step (±5-10°) costs under 2 %, a walked corner of 30° per
    /// step 13 %. false: off (docs/validation-heading.md, "Turning steps")
    bool turnLengthCosine = true;
    double turnLengthMinFactor = 0.2;  ///< the least a turning step keeps of its length (0-1)
    /// (addition) a frontal step followed only by a candidate that the §8 degenerate test,
    /// asked when the step becomes final, would drop or merge away (the trunk swaying as the
    /// walker stands after the walk; nothing frontal after it within a pause) ends its bout:
    /// the walk's last step takes the bout-edge rules (boutEdgeLengthFactor, boutEdgeTypes).
    /// Declines, never waits, while what follows the candidate is not known yet. The same
    /// reading (with nothing or a pause after the candidate) tells handlingTiltChange_deg that
    /// a step ends the walk. false: only a pause, a sidestep or nothing ends a bout, as before
    /// the sixteenth session
    bool boutEndPastRest = true;

    // batch
    double processingRate_hz = 100.0;  ///< non-uniform input is resampled to this rate [Hz]
    double maxGap_s = 0.1;             ///< resampling: longer source intervals are gaps [s]
};

enum class StepAxis { Frontal, Lateral };
const char* stepAxisName(StepAxis a);  ///< "frontal", "lateral"

enum class StepCorrection { None, MergedDegenerate, Reclassified, MergedPivot, ConfirmedOpening };
/// "none", "merged", "reclassified", "merged_pivot" (a turn's pivot joined it:
/// StepSettings::pivotDensityFraction), "confirmed_opening" (a sidestep bout's first step,
/// kept because the next sidestep continued the bout: StepSettings::lateralOpeningConfirm)
const char* stepCorrectionName(StepCorrection c);

/// What decided a step (§5-8).
struct StepEvidence {
    StepAxis axis = StepAxis::Frontal;  ///< the axis that segmented it
    double areaDensity_ms2 = 0.0;       ///< triangle area / base duration on its axis (§7)
    double areaThreshold_ms2 = 0.0;     ///< the adaptive threshold it was compared with (frontal)
    double frontalLead_s = 0.0;  ///< vertical-max time − frontal-max time, wrapped to ±T/2 (§6)
    /// phaseClassification: phase of the frontal fundamental ahead of the vertical one at the
    /// step frequency, (−180, 180] (> 0: forward, §6); NaN when not measured [°]
    double phase_deg = std::numeric_limits<double>::quiet_NaN();
    /// On its axis: f, or the signal of its lateral lane (l, or −l for a step to the right:
    /// StepSettings::lateralMirrorLane).
    double riseSlope_ms3 = 0.0;  ///< mean slope start→max on its axis (§6)
    double fallSlope_ms3 = 0.0;  ///< mean slope max→end on its axis, as a positive number
    double maxPosition = 0.0;    ///< position of the axis maximum in the step, 0..1 (§7)
    double frontalRange_ms2 = 0.0, lateralRange_ms2 = 0.0, verticalRange_ms2 = 0.0;
    double strength = 0.0;  ///< own-axis range / other horizontal range (merge, §7)
    StepType slopeType = StepType::Unknown;  ///< what the slope method says (§6, §8)
    StepCorrection correction = StepCorrection::None;
    /// the first or the last frontal step of its bout (its length × boutEdgeLengthFactor)
    bool boutEdge = false;
    /// |net vertical rotation| from the step's start to its end / its duration; NaN without a
    /// gyro [°/s]
    double turnRate_dps = std::numeric_limits<double>::quiet_NaN();
    /// net vertical rotation of the trunk from the step's final start to its end (a merged
    /// step's whole span), clockwise positive; NaN without a gyro [°]
    double turn_deg = std::numeric_limits<double>::quiet_NaN();
    /// the factor StepSettings::turnLengthCosine applied to its length (1: none)
    double turnLengthFactor = 1.0;
    /// every factor on its length besides K and its type's: boutEdgeLengthFactor at a bout's
    /// edge × turnLengthFactor (Step::length_m = K_type · range^¼ · lengthWeight)
    double lengthWeight = 1.0;
    /// a frontal step above StepSettings::turningStepRate_dps: forward, whatever its phase
    bool turning = false;
    /// The unit's tilt change across the step: the angle between the mean specific force
    /// (sensor frame) over one step duration centred on the step's start and over one
    /// centred on its end, both within the samples the detector holds when the step becomes
    /// final (StepSettings::handlingTiltChange_deg) [°]
    double tiltChange_deg = 0.0;
    /// It ends or starts at the boundary that splitting a vertical window gave
    /// (StepSettings::missedCrossingDipFraction)
    bool missedCrossing = false;
};

struct Step {
    double start_s = 0.0;  ///< delay-corrected, on the input clock
    double end_s = 0.0;
    StepType type = StepType::Unknown;
    StepEvidence evidence;
    double length_m = 0.0;
    double directionOffset_deg = 0.0;  ///< 0 forward, 180 backward, −90 left, +90 right (§9)
};

/// Internal state the GUI can plot (the last sample's values and flags).
struct StepDetectorState {
    double time_s = 0.0;
    double frontal_ms2 = 0.0, lateral_ms2 = 0.0, vertical_ms2 = 0.0;  ///< filtered, walking frame
    Eigen::Vector3d gravity_sensor = Eigen::Vector3d::Zero();
    Eigen::Matrix3d R_walk_sensor = Eigen::Matrix3d::Identity();
    double hysteresis_ms2 = 0.0;     ///< current vertical mean-crossing hysteresis
    double areaThreshold_ms2 = 0.0;  ///< current frontal area-density threshold
    bool verticalAboveMean = false;  ///< inside an upward vertical lobe
    bool frontalStart = false;       ///< a frontal step start was found at this update
    bool lateralStart = false;       ///< a lateral step start was found at this update
    bool mountingLearning = false;   ///< auto mounting still learning
    std::size_t pendingSteps = 0;    ///< steps waiting for their final decision
    std::size_t frontalCandidates = 0, lateralCandidates = 0;
    std::size_t frontalRejected = 0, lateralRejected = 0, mergeDropped = 0;
    std::size_t handlingDropped = 0;  ///< StepSettings::handlingTiltChange_deg
    std::size_t missedCrossings = 0;  ///< windows split (StepSettings::missedCrossingDipFraction)
};

/// The streaming step detector (§2-9).
class StepDetector {
  public:
    /// `rate_hz`: the fixed rate of the samples that will be pushed (25-400 Hz).
    explicit StepDetector(double rate_hz, const StepSettings& settings = {});
    ~StepDetector();
    StepDetector(StepDetector&&) noexcept;
    StepDetector& operator=(StepDetector&&) noexcept;

    void reset();
    /// One sample: time on the input clock and specific force in the sensor frame [m/s²].
    void update(double time_s, const Eigen::Vector3d& acc_sensor);
    /// The same with the angular rate [rad/s]: gyroAxes 3 (all three axes), 1 (a single
    /// gyro about sensor z, gyro_sensor.z()) or 0 (none). Only the turn of each step is taken
    /// from it (StepSettings::turningStepRate_dps).
    void update(double time_s, const Eigen::Vector3d& acc_sensor,
                const Eigen::Vector3d& gyro_sensor, int gyroAxes);
    /// End of input: decides every pending step.
    void flush();
    /// The steps that became final since the last call, in time order.
    std::vector<Step> takeSteps();

    const StepDetectorState& state() const;
    const StepSettings& settings() const;
    double rate_hz() const;
    /// Low-frequency group delay of the low-pass, subtracted from event times [s].
    double filterDelay_s() const;
    /// The frontal unit vector in the sensor frame currently in use.
    Eigen::Vector3d frontal_sensor() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> d_;
};

/// Feeds a StepDetector from a recording's channels: its acceleration and, when it has one,
/// its angular rate (3 axes, or a single gyro taken as about sensor z). The batch, the review
/// pipeline and the tests push samples through it alike.
class StepInputReader {
  public:
    /// Throws std::invalid_argument without a 3-axis acceleration channel.
    explicit StepInputReader(const Recording& rec);
    int gyroAxes() const { return gyroAxes_; }
    Eigen::Vector3d acc(std::size_t i) const;  ///< specific force of sample i [m/s²]
    /// Pushes sample i at time_s; returns its specific force.
    Eigen::Vector3d push(StepDetector& det, double time_s, std::size_t i) const;

  private:
    const std::vector<double>* acc_[3] = {nullptr, nullptr, nullptr};
    const std::vector<double>* gyro_[3] = {nullptr, nullptr, nullptr};
    int gyroAxes_ = 0;
};

struct StepDetectionResult {
    std::vector<Step> steps;
    double rate_hz = 0.0;  ///< processing rate
    bool resampled = false;
    std::size_t samples = 0;  ///< processed samples
    Eigen::Vector3d frontal_sensor = Eigen::Vector3d::UnitX();
    /// Steps dropped as the unit being handled (StepSettings::handlingTiltChange_deg)
    std::size_t handlingDropped = 0;
    /// Vertical windows split in two (StepSettings::missedCrossingDipFraction)
    std::size_t missedCrossings = 0;
};

/// The recording the batch detection runs on: `rec` itself when its time base is uniform,
/// else the copy resampled to settings.processingRate_hz (maxGap_s: gaps), held in
/// `storage`; `rate_hz` is the rate to process at. detectSteps(), checkMounting() and the
/// review pipeline read their input through it.
const Recording& stepDetectionInput(const Recording& rec, const StepSettings& settings,
                                    ResampleResult& storage, double& rate_hz);

/// How far a configured mounting lies from the walk's own frontal axis (§2; the walk learnt as
/// Mounting::Auto learns it: the axis of the frontal swing, with the sign that makes the walk
/// forward).
struct MountingCheck {
    /// a configured mounting (not Auto) and a walk long enough to learn from (as many
    /// seconds of walking as autoMountingLearn_s, or 20 steps)
    bool checked = false;
    Eigen::Vector3d learnt_sensor = Eigen::Vector3d::UnitX();  ///< the walk's frontal axis
    Mounting nearest = Mounting::PlusX;  ///< the signed sensor axis nearest to it
    /// between the configured frontal axis and the learnt one, both on the horizontal plane
    /// of the recording's mean specific force, 0-180 [°]
    double angle_deg = 0.0;
    /// the configured axis is nearly vertical in this walk (less than frontalHorizontalMin of
    /// it horizontal): the detector then uses the most horizontal sensor axis instead (§2)
    bool verticalMounting = false;
    /// angle_deg above StepSettings::mountingCheckAngle_deg, or a vertical mounting
    bool mismatch = false;
    std::size_t learntSteps = 0;  ///< steps of the learning run
};
/// Runs the detection with Mounting::Auto until the axis is frozen (autoMountingLearn_s of
/// walking: a fixed cost, whatever the recording's length) and compares. Nothing is checked
/// for an Auto mounting, without 3-axis acceleration, or for a walk too short to learn from.
MountingCheck checkMounting(const Recording& rec, const StepSettings& settings);
/// What a mismatch means, for an operator ("the mounting +z is nearly vertical in this walk,
/// and the walk's frontal axis is nearest -y", ...): no file name, no remedy; empty without
/// a mismatch.
std::string mountingCheckMessage(const MountingCheck& check, Mounting configured);

/// The recording's stated placement of the unit (metadata `position` or `placement`, e.g.
/// the IPOL file suffixes `_lf` / `_rf`), when it is one the PNS step method does not cover:
/// a foot, ankle, shank or shoe. A sensor there sees its own foot's strides, not the trunk's
/// steps (IPOL 1-1's left foot: 16 steps for 35). For an operator, no file name; empty for a
/// trunk-worn unit, an armband or no stated placement.
std::string placementWarning(const Recording& rec);

/// The recording's attitude spread against StepSettings::handTurnedMedianTilt_deg: a unit
/// turned by hand (a calibration rotation), whose steps are not a walker's. For an operator,
/// no file name; empty for a worn unit, a recording shorter than 5 s or the check off.
std::string handTurnedWarning(const Recording& rec, const StepSettings& settings = {});
/// How the unit's attitude moved over a recording, from its 1 s mean specific forces (what
/// handTurnedWarning() reads); NaN under 5 such seconds.
struct AttitudeSpread {
    /// median angle of the 1 s directions from their mean direction [°] (90 when they cancel)
    double medianFromUsual_deg = std::numeric_limits<double>::quiet_NaN();
    /// 90th percentile of the angle between consecutive 1 s directions [°]
    double changeP90_deg = std::numeric_limits<double>::quiet_NaN();
    std::size_t seconds = 0;       ///< 1 s windows (a window spanning a gap counts once)
    std::size_t largeChanges = 0;  ///< consecutive changes above largeChange_deg
};
AttitudeSpread attitudeSpread(const Recording& rec, double largeChange_deg = 20.0);
/// What the operator should know about a recording before trusting its steps:
/// placementWarning() and handTurnedWarning(), the non-empty ones.
std::vector<std::string> recordingWarnings(const Recording& rec, const StepSettings& settings = {});

/// Batch entry point over a whole recording: resamples when its time base is
/// not uniform or its rate is outside 25-400 Hz, then runs StepDetector.
StepDetectionResult detectSteps(const Recording& rec, const StepSettings& settings = {});

/// Reads settings from a JSON object text (keys as in docs/settings.md, e.g.
/// {"lateralWindow_s": 1.0, "mounting": "auto"}). Throws std::invalid_argument
/// on unknown keys or wrong types.
StepSettings stepSettingsFromJson(const std::string& jsonText, const StepSettings& base = {});

/// Throws std::invalid_argument naming the first setting outside its range
/// (ranges in docs/settings.md). The detector checks its settings with it.
void validateStepSettings(const StepSettings& settings);

}  // namespace pednav
