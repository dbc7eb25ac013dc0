// One trial page: click-to-play videos, answer enabled after every video has played to the end,
// a per-trial event log, and a submit that retries with the same idempotency key until stored.
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("trial-data").textContent);
  // The page's language: texts come from the translation catalog (evalsite.studies.i18n).
  var TEXT = JSON.parse(document.getElementById("trial-text").textContent);
  var csrf = document.querySelector("[name=csrfmiddlewaretoken]").value;
  // Set here, not in a style attribute: the Content-Security-Policy allows no inline styles.
  var fill = document.querySelector(".progress-fill[data-percent]");
  if (fill) fill.style.width = Number(fill.dataset.percent) + "%";
  var t0 = performance.now();
  var log = [];
  var videos = Array.prototype.slice.call(document.querySelectorAll("video.stimulus, audio.stimulus"));
  var playButtons = Array.prototype.slice.call(document.querySelectorAll("button.play"));
  var ended = videos.map(function () { return false; });
  var furthest = videos.map(function () { return 0; });
  var slider = document.getElementById("score");
  var choices = Array.prototype.slice.call(document.querySelectorAll("button.choice"));
  var submitButton = document.getElementById("submit");
  var statusLine = document.getElementById("status");
  var touched = false;
  var side = null;
  // Category pages (ACR, CMOS): each choice button carries the score it stands for.
  var scoreChoices = choices.filter(function (b) { return b.dataset.score !== undefined; });
  var chosenScore = null;
  var answerableAt = null;
  // Once sent, the answer is frozen: the controls stay locked and Submit resends exactly this payload
  // (same key, same value) until the server has stored it, so what is shown is what is stored.
  var sending = false;
  var sentPayload = null;
  var devices = {};  // how the answer was given: "keyboard", "mouse", "touch", "pen"
  var failButton = document.getElementById("fail");
  var failConfirm = document.getElementById("fail-confirm");
  var LOAD_FAILED = TEXT.load_failed;

  var KEPT = { play: true, ended: true, submit: true, slider_first_touch: true, error: true };
  function now() { return Math.round(performance.now() - t0); }
  function note(type, video, extra) {
    var event = { t: now(), type: type };
    if (video !== null) event.video = video;
    for (var k in extra || {}) event[k] = extra[k];
    // The server keeps 500 events; the last 30 places are kept for the ones it checks the timing with.
    if (log.length < 470 || (log.length < 500 && KEPT[type])) log.push(event);
  }
  function say(text) { statusLine.textContent = text; }
  function allEnded() { return ended.every(Boolean); }
  function answered() { return slider ? touched : (side !== null || chosenScore !== null); }

  function refresh() {
    var locked = sending || sentPayload !== null;
    if (slider) slider.disabled = !allEnded() || locked;
    choices.forEach(function (b) { b.disabled = !allEnded() || locked; });
    submitButton.disabled = sending || !(sentPayload !== null || (allEnded() && answered()));
  }
  // "Video does not play" is offered only once the rater pressed Play or the browser reported trouble.
  function offerFail() { if (failButton && sentPayload === null) failButton.hidden = false; }

  videos.forEach(function (video, i) {
    var label = video.dataset.label || "main";
    ["play", "pause", "waiting", "stalled", "playing"].forEach(function (name) {
      video.addEventListener(name, function () { note(name, label); });
    });
    ["waiting", "stalled"].forEach(function (name) { video.addEventListener(name, offerFail); });
    video.addEventListener("timeupdate", function () {
      if (!video.seeking && video.currentTime > furthest[i]) furthest[i] = video.currentTime;
    });
    // Seeking back is a replay; starting or seeking past what has been watched is not allowed.
    function holdBack() {
      if (!ended[i] && video.currentTime > furthest[i] + 0.3) {
        note("seek_blocked", label);
        video.currentTime = furthest[i];
      }
    }
    video.addEventListener("seeking", holdBack);
    video.addEventListener("loadedmetadata", holdBack);
    video.addEventListener("play", holdBack);
    video.addEventListener("ended", function () {
      note("ended", label);
      furthest[i] = video.duration;
      if (!ended[i]) {
        ended[i] = true;
        if (allEnded()) answerableAt = performance.now();
      }
      playButtons[i].disabled = false;
      if (playButtons[i].dataset.replay) playButtons[i].textContent = playButtons[i].dataset.replay;
      refresh();
    });
    function failed() {
      note("error", label, { code: video.error ? video.error.code : 0 });
      playButtons[i].disabled = false;
      offerFail();
      say(LOAD_FAILED);
    }
    video.addEventListener("error", failed);
    if (video.error) failed();  // it failed before this script ran
  });

  function play(i) {
    if (!videos[i] || sending) return;
    videos.forEach(function (other, j) { if (j !== i && !other.paused) other.pause(); });
    var video = videos[i];
    if (video.ended || (ended[i] && video.currentTime >= video.duration - 0.05)) video.currentTime = 0;
    playButtons[i].disabled = true;
    offerFail();
    var started = video.play();
    if (started && started.catch) {
      started.catch(function (err) {
        note("play_rejected", video.dataset.label || "main", { name: err.name });
        playButtons[i].disabled = false;
        say(video.error ? LOAD_FAILED : TEXT.not_started);
      });
    }
  }
  playButtons.forEach(function (b) {
    b.addEventListener("click", function () { play(Number(b.dataset.play)); });
  });

  document.addEventListener("visibilitychange", function () {
    note("visibility", null, { state: document.visibilityState });
  });

  var lastDevice = "mouse";
  function touch(device) {
    device = device || lastDevice;
    devices[device] = true;
    if (!touched) {
      touched = true;
      slider.classList.remove("untouched");
      note("slider_first_touch", null, { device: device, value: Number(slider.value) });
    }
    slider.setAttribute("aria-valuetext", Number(slider.value).toFixed(2));
    refresh();
  }
  // Keyboard raters are no more anchored than mouse raters: the first arrow or page key shows the
  // thumb at this trial's own random start (drawn by the server from the rater's seed, and logged),
  // never at the midpoint; a digit key 0-9 puts it at once at that tenth... ninth of the scale.
  function nudge(delta, absolute) {
    if (slider.disabled) return;
    var low = Number(slider.min), high = Number(slider.max);
    var value;
    if (absolute !== undefined) value = absolute;
    else if (!touched) value = data.key_start !== undefined ? data.key_start : (low + high) / 2;
    else value = Number(slider.value) + delta * (high - low) / 5;
    slider.value = String(Math.min(high, Math.max(low, value)));
    touch("keyboard");
  }
  if (slider) {
    slider.addEventListener("input", function () { touch(); });
    slider.addEventListener("pointerdown", function (e) {
      lastDevice = e.pointerType || "mouse";
      if (!slider.disabled) touch(lastDevice);
    });
  }

  function pick(button) {
    if (!button || button.disabled) return;
    choices.forEach(function (b) { b.setAttribute("aria-pressed", String(b === button)); });
    if (button.dataset.score !== undefined) {
      chosenScore = Number(button.dataset.score);
      note("choose", null, { score: chosenScore });
    } else {
      side = button.dataset.side;
      note("choose", null, { side: side });
    }
    refresh();
  }
  function choose(which) {
    pick(choices.filter(function (b) { return b.dataset.side === which; })[0]);
  }
  // Arrow keys walk along the categories from the one chosen (or from the middle), focus following.
  function walkChoices(delta) {
    var at = scoreChoices.findIndex(function (b) { return b.getAttribute("aria-pressed") === "true"; });
    var next = at < 0 ? Math.floor(scoreChoices.length / 2) : Math.min(scoreChoices.length - 1, Math.max(0, at + delta));
    pick(scoreChoices[next]);
    if (!scoreChoices[next].disabled) scoreChoices[next].focus();
  }
  choices.forEach(function (b) {
    b.addEventListener("click", function (e) {
      if (e.detail > 0) devices[lastDevice] = true;  // a real click (detail 0: Enter/Space on the button)
      pick(b);
    });
    b.addEventListener("pointerdown", function (e) { lastDevice = e.pointerType || "mouse"; });
  });

  document.addEventListener("keydown", function (e) {
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    var onButton = e.target && e.target.tagName === "BUTTON";
    var key = e.key;
    var step = e.shiftKey ? 0.01 : 0.1;
    if (scoreChoices.length) {
      var keyed = scoreChoices.filter(function (b) { return b.dataset.key === key; })[0];
      if (keyed) { e.preventDefault(); devices.keyboard = true; pick(keyed); return; }
      var walk = { ArrowLeft: -1, ArrowUp: -1, ArrowRight: 1, ArrowDown: 1 };
      if (key in walk) { e.preventDefault(); devices.keyboard = true; walkChoices(walk[key]); return; }
      if (videos.length === 1 && (key === " " || key === "p") && !onButton) { e.preventDefault(); play(0); return; }
      if (videos.length === 2 && (key === "1" || key === "2")) { play(Number(key) - 1); return; }
    } else if (slider) {
      var moves = { ArrowLeft: -step, ArrowDown: -step, ArrowRight: step, ArrowUp: step, PageDown: -0.5, PageUp: 0.5 };
      if (key in moves) { e.preventDefault(); nudge(moves[key]); return; }
      if (key === "Home") { e.preventDefault(); nudge(0, Number(slider.min)); return; }
      if (key === "End") { e.preventDefault(); nudge(0, Number(slider.max)); return; }
      if (/^[0-9]$/.test(key)) {
        e.preventDefault();
        var low = Number(slider.min), high = Number(slider.max);
        nudge(0, low + (high - low) * Number(key) / 9);
        return;
      }
      if ((key === " " || key === "p") && !onButton) { e.preventDefault(); play(0); return; }
    } else {
      if (key === "1") { play(0); return; }
      if (key === "2") { play(1); return; }
      if (key === "a" || key === "A" || key === "ArrowLeft") { e.preventDefault(); devices.keyboard = true; choose("left"); return; }
      if (key === "b" || key === "B" || key === "ArrowRight") { e.preventDefault(); devices.keyboard = true; choose("right"); return; }
      if (key === "n" || key === "N") { devices.keyboard = true; choose("none"); return; }
    }
    // On a category the arrows chose, Enter submits (the category is already picked); Space picks.
    var onCategory = onButton && e.target.classList.contains("category");
    if (key === "Enter" && (!onButton || onCategory) && !submitButton.disabled) { e.preventDefault(); submitButton.click(); }
  });

  // One key per trial, kept across reloads, so every retry of this answer is recognised as the same;
  // sending and retrying is answer.js's, shared with the multi-stimulus page.
  var key = VPLAnswer.attemptKey(data.trial);
  var page = {
    data: data, csrf: csrf, text: TEXT, say: say, note: note,
    // Refused, not stored: the rater may change the answer and try again.
    refused: function () { sending = false; sentPayload = null; refresh(); },
    gaveUp: function () { sending = false; refresh(); },
    elsewhere: function () { sending = false; VPLAnswer.showAnsweredElsewhere(page, submitButton); },
  };
  function send(payload) { return VPLAnswer.send(page, payload); }

  function submit(failed) {
    if (sending) return;
    if (sentPayload !== null) {  // resend the frozen answer after the retries gave up
      sending = true;
      refresh();
      say(TEXT.saving);
      send(sentPayload);
      return;
    }
    sending = true;
    refresh();
    playButtons.forEach(function (b) { b.disabled = true; });
    videos.forEach(function (v) { v.pause(); });
    if (failButton) failButton.hidden = true;
    if (failConfirm) failConfirm.hidden = true;
    note("submit", null, { devices: Object.keys(devices).sort().join(",") });
    var from = failed || answerableAt === null ? t0 : answerableAt;
    var payload = {
      key: key,
      played_to_end: allEnded(),
      playback_failed: failed,
      response_time_ms: Math.round(performance.now() - from),
      page_time_ms: now(),
      log: log,
    };
    if (!failed) {
      if (slider) payload.score = Number(slider.value);
      else if (scoreChoices.length) payload.score = chosenScore;
      else payload.side = side;
    }
    sentPayload = payload;
    say(TEXT.saving);
    send(payload);
  }

  submitButton.addEventListener("click", function () { if (!submitButton.disabled) submit(false); });
  // "Video does not play" asks first: a slip must not skip the page.
  failButton.addEventListener("click", function () {
    failConfirm.hidden = false;
    document.getElementById("fail-yes").focus();
  });
  document.getElementById("fail-yes").addEventListener("click", function () { submit(true); });
  document.getElementById("fail-no").addEventListener("click", function () {
    failConfirm.hidden = true;
    failButton.focus();
  });
  document.getElementById("go-on").addEventListener("click", function () { location.replace(data.home_url); });
  refresh();
})();
