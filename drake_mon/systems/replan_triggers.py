"""The Replanner's triggers and what they read: the window running out, the pace law
saturated, the leaders' virtual-time error, the drift of the predicted arrival, the predicted
miss and a stop as a hold (step 3 of :mod:`drake_mon.systems.replanner`), with the target's
timing estimate and the switch-time arithmetic."""

from __future__ import annotations

import math

import numpy as np

from drake_mon.replanning.hold import hold_state
from drake_mon.replanning.rotation import GONE
from drake_mon.replanning.warp import blend_fade
from drake_mon.systems.pace import measured_target_time
from drake_mon.systems.replan_book import HOLD, LAST_FAILURE, LAST_SWITCH, SAT_SINCE, WINDOW_END

FIRED_TRIGGERS = ("window", "saturation", "gamma_error", "drift", "fault", "predicted_miss",
                  "stop", "moved")
"""The triggers a replan record names (``replanning.records[].trigger``): the "window"
trigger of ``monitoring.triggers``, those of its "coordination" trigger ("predicted_miss",
"stop" and "moved" with ``monitoring.miss_share``), and "fault" (a vehicle learned lost)
(:meth:`Triggers._trigger`)."""


class Triggers:
    """The trigger checks of :class:`~drake_mon.systems.replanner.Replanner` (a mixin: it
    reads the Replanner's scenario, config, input ports and state)."""

    def _trigger(self, context, xd, t, gamma, warp, book, passed, done):
        """The name of the trigger that holds at this check, or None. ``passed``: which
        vehicles have passed the intercept the plan in force was made for; ``done``: the
        intercepts each vehicle has passed."""
        c = self.config
        self.rate_estimate(context, observe=True)  # the drift trigger's fit sees every check
        triggers = c.triggers
        retry = t - book[LAST_FAILURE] >= c.holdoff - 1e-9
        learned = np.array(xd.get_vector(self._lost).value()) == 1
        if retry and (learned & (done < GONE)).any():
            return "fault"  # a vehicle learned lost: its instants go to the others
        holding = c.miss_share is not None and book[HOLD] >= 0  # no window trigger in a hold
        if "window" in triggers and retry and not holding and (
                passed.any() or gamma.sum() / self.n >= book[WINDOW_END] - c.lead):
            return "window"
        if "coordination" not in triggers:
            return None
        saturated = np.array(self._saturated.Eval(context))
        if np.all(saturated != 0):
            if book[SAT_SINCE] < 0:
                book[SAT_SINCE] = t
        else:
            book[SAT_SINCE] = -1.0
        settled = t - book[LAST_SWITCH] >= c.holdoff - 1e-9 and retry
        if not settled:
            return None
        if c.miss_share is not None:  # a hold: the pace law at its bound is expected
            held = self._hold(context, t, book)
            if held == "stop":
                return "stop"
            if held == "moved":
                return "moved"
            if held == "":  # the hold renewed when its loiter enters its last loop
                return "stop" if gamma.sum() / self.n >= book[WINDOW_END] else None
        if book[SAT_SINCE] >= 0 and t - book[SAT_SINCE] >= c.saturation_time - 1e-9:
            return "saturation"
        if self.pace_error(context, t, gamma, warp, xd) > c.gamma_error:
            return "gamma_error"
        if c.drift is not None and self.drift(context, t, warp, done) > 0:
            return "drift"
        if c.miss_share is not None and (np.max(self.predicted_miss(context, t, gamma, warp,
                                                                    done))
                                         > c.miss_share * self.scenario.planner.epsilon):
            return "predicted_miss"
        return None

    def _hold(self, context, t, book):
        """A stop as a hold (``monitoring.miss_share``, :mod:`drake_mon.replanning.hold`):
        "stop" when the estimated rate comes within ``miss_sigmas`` σ_r of 0 (the hold
        begins, book[HOLD] = t), "moved" when a hold ends (the rate above 2 ``miss_sigmas``
        σ_r), "" while it lasts (no coordination trigger), None outside a hold
        (:func:`~drake_mon.replanning.hold.hold_state`)."""
        est = self.timing_estimate(context, t)
        if est is None:
            return None
        _, rate, cov = est
        state = hold_state(rate, cov[2], self.config.miss_sigmas, self.config.min_rate,
                           book[HOLD] >= 0)
        if state == "stop":
            book[HOLD] = t
        elif state == "moved":
            book[HOLD] = -1.0
        return state

    def timing_estimate(self, context, t):
        """(T̂ [s], r̂ [–], (P_γγ [s²], P_γr [s], P_rr [–])): the target's virtual time at t,
        its rate and their covariance — the Kalman filter's (``target.estimator: kalman``;
        its latest estimate predicted to t, :func:`~drake_mon.systems.target_estimator.predict`)
        or else the leaders' samples extrapolated to t with the ``rate_window`` fit's rate and
        σ_r (P_γγ one sample's σ_γ², P_γr 0); None while the fit has too few samples."""
        from drake_mon.systems.target_estimator import TimingModel, predict

        s = self._samples(context, t)
        T = float(np.mean(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t)))
        target = self.scenario.target
        if self._covariance is not None:  # every leader's row is the one estimate
            model = getattr(self, "_model", None) or TimingModel.of(target)
            self._model = model
            _, cov = predict((s[0, 0], s[0, 1]), np.array(self._covariance.Eval(context)),
                             max(t - s[0, 2], 0.0), model.q)
            return T, float(s[0, 1]), cov
        fit = self.rate_estimate(context)
        if fit is None:
            return None
        sigma_gamma = max(target.sensor_noise, 1e-3) / target.nominal_speed
        return T, fit.rate, (sigma_gamma ** 2, 0.0, fit.sigma ** 2)

    def predicted_miss(self, context, t, gamma, warp, done) -> np.ndarray:
        """Per vehicle, the predicted miss at its next intercept [m]
        (:func:`drake_mon.replanning.prediction.predicted_miss` of :meth:`timing_estimate`
        against the warp, plus the tracking error ‖(x_i, y_i) − p_i(γ_i)‖ now), for the
        vehicles whose next intercept is within ``lead`` clock s (the window trigger's
        horizon: a farther one is replanned before it comes); −∞ for the others and while
        there is no estimate."""
        from drake_mon.replanning.prediction import predicted_miss

        est = self.timing_estimate(context, t)
        if est is None:
            return np.full(self.n, -math.inf)
        T, rate, cov = est
        pose = np.array(self._pose.Eval(context)).reshape(-1, 3)[:, :2]
        ref = np.array(self._reference.Eval(context)).reshape(-1, 6)[:, :2]
        tracking = np.linalg.norm(pose - ref, axis=1)
        c = self.config
        authority = c.drift_share * self.scenario.coordination.gamma_dot_d_max * warp.rate
        return predicted_miss(T, rate, cov, warp.target_time(gamma), self._next_times(done),
                              warp.rate, self.scenario.target.nominal_speed, c.miss_sigmas,
                              authority, tracking, horizon=c.lead)

    def drift(self, context, t, warp, done) -> float:
        """How far (clock s) the worst vehicle's next intercept has drifted beyond what the
        plan absorbs: the target's arrival there predicted at the fitted rate of the
        leaders' samples (:meth:`rate_estimate`) against the warp's rate, minus
        max(drift, drift_share γ̇_d,max × time to go) + drift_sigmas × its standard error
        (:func:`drake_mon.replanning.prediction.drift_excess`); > 0 triggers
        (``monitoring.drift``); −∞ while the fit has too few samples."""
        from drake_mon.replanning.prediction import drift_excess

        c = self.config
        estimate = self.rate_estimate(context)
        if estimate is None:
            return -math.inf
        s = self._samples(context, t)
        seen = float(np.mean(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t)))
        ahead = self._next_times(done) - seen
        ahead = ahead[done < GONE]
        return float(np.max(drift_excess(
            ahead, warp.rate, estimate, c.min_rate, c.max_rate, c.drift, c.drift_share,
            self.scenario.coordination.gamma_dot_d_max, c.drift_sigmas)))

    def rate_estimate(self, context, observe: bool = False):
        """The windowed fit of the leaders' γ̂_t samples (``monitoring.rate_window``;
        :class:`drake_mon.replanning.prediction.RateFit`), or None before it has enough;
        ``observe``: first add the samples at the input now (each check does, once)."""
        from drake_mon.replanning.prediction import RateFit

        fit = getattr(self, "_rate_fit", None)
        if fit is None:
            target = self.scenario.target
            fit = self._rate_fit = RateFit(self.config.rate_window,
                                           target.sensor_noise / target.nominal_speed)
        if observe:
            fit.add_samples(self._sample.Eval(context))
        return fit.estimate()

    def _next_times(self, done, rotation=None) -> np.ndarray:
        """T of each vehicle's next instant ``done`` under ``rotation`` (default: the
        rotation in force) [s]."""
        return (self._in_force if rotation is None else rotation).time(done)

    def _view(self, context, t, warp, xd):
        """What each leader's pace law sees of the target at t (fleet virtual time [s]):
        through ``warp``, plus the fading offset of the last switch when ``xd`` is given —
        the laws of PacePI and the warp block (:func:`~drake_mon.systems.pace.
        measured_target_time`, :func:`~drake_mon.replanning.warp_fleet_time`,
        :func:`~drake_mon.replanning.blend_fade`), evaluated here on floats."""
        s = np.array(self._sample.Eval(context)).reshape(-1, 3)
        seen = warp.fleet_time(measured_target_time(s[:, 0], s[:, 1], s[:, 2], t))
        blend = float(self.config.pace_blend)
        if xd is not None and blend > 0:
            off = np.array(xd.get_vector(self._offset_state).value())
            seen = seen + off[:-1] * blend_fade(t, off[-1], blend)
        return seen

    def pace_error(self, context, t, gamma, warp, xd=None) -> float:
        """max over the leaders known to see the target of |γ̂_t − γ_i| as the pace law sees
        it at t [s] (with the fading offset of the last switch when ``xd`` is given)."""
        error = np.abs(self._view(context, t, warp, xd) - gamma[self._owners(t)])
        seeing = self._seeing(t) if self._fault_plan else np.ones(len(error), bool)
        return float(np.max(error[seeing])) if seeing.any() else 0.0

    def _switch_time(self, t, latency):
        """t + latency rounded up to the check grid (at least the next check)."""
        steps = max(1, math.ceil(latency / self.period - 1e-9))
        return t + steps * self.period

    def _imminent(self, context, t, gamma, warp, done, latency):
        """The vehicle whose next intercept (under the warp in force) is less than
        ``min_lead`` after the switch, or None."""
        t_s = self._switch_time(t, latency)
        gamma_dot = np.array(self._gamma_dot.Eval(context))
        G = warp.fleet_time(self._next_times(done))
        close = np.flatnonzero(G - (gamma + gamma_dot * (t_s - t)) < self.config.min_lead)
        return int(close[0]) if len(close) else None

    def _nearest(self, warp, gamma_a, done, rotation=None) -> int:
        """The vehicle whose next instant ``done`` (under ``warp`` and ``rotation``, by
        default the one in force) comes first after γ_a."""
        G = warp.fleet_time(self._next_times(done, rotation))
        ahead = np.where(G >= gamma_a, G - gamma_a, np.inf)
        return int(np.argmin(ahead))
