// bike_pin replay harness: feeds the embedded meshcat command stream to the viewer and
// wires the play / pause / scrub bar. Inlined into the page by bike_pin.replay.
//
// URL hash (used by the browser test and bike_pin.replay.screenshot):
//   #t=3.5   freeze at playback time 3.5 s, hide the controls (for screenshots)
// State for tests: window.bikePin and <pre id="bike-pin-status"> (JSON text).
(function () {
  "use strict";
  var status = document.getElementById("bike-pin-status");
  try {
    var scene = JSON.parse(document.getElementById("bike-pin-scene").textContent);
    var info = scene.info;
    var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
    var decode = function (s) {
      var bin = atob(s), a = new Uint8Array(bin.length);
      for (var i = 0; i < bin.length; i++) a[i] = bin.charCodeAt(i);
      return a;
    };
    scene.commands.forEach(function (c) { viewer.handle_command_bytearray(decode(c)); });
    var anim = viewer.animator;
    var duration = anim.duration || info.duration;

    var hash = {};
    location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("=");
      if (p[0]) hash[decodeURIComponent(p[0])] = decodeURIComponent(p[1] || "");
    });

    var bar = {
      play: document.getElementById("bike-pin-play"),
      scrub: document.getElementById("bike-pin-scrub"),
      time: document.getElementById("bike-pin-time"),
      speed: document.getElementById("bike-pin-speed")
    };
    bar.scrub.max = String(duration);
    bar.scrub.step = String(1 / info.fps);

    var THREE_Vector = function (o) {
      var e = o.matrixWorld && o.matrixWorld.elements;
      return e ? [e[12], e[13], e[14]].map(function (x) { return Math.round(x * 1000) / 1000; }) : null;
    };
    var seek = function (t) {
      t = Math.max(0, Math.min(duration, Number(t)));
      if (!anim.actions.some(function (a) { return a.isRunning() || a.paused === false; })) {
        anim.actions.forEach(function (a) { a.play(); });
      }
      anim.seek(t);
      anim.display_progress(t);
      return t;
    };
    var show = function () {
      var t = anim.time || 0;
      bar.scrub.value = String(t);
      bar.time.textContent = (info.t0 + t * info.speed).toFixed(2) + " s";
      bar.play.textContent = anim.playing ? "pause" : "play";
    };
    bar.play.addEventListener("click", function () {
      if (anim.playing) anim.pause(); else anim.play();
      show();
    });
    bar.scrub.addEventListener("input", function () { seek(bar.scrub.value); show(); });
    bar.speed.addEventListener("change", function () { anim.mixer.timeScale = Number(bar.speed.value); });
    (function loop() { show(); requestAnimationFrame(loop); })();

    var state = { ready: true, duration: duration, fps: info.fps, frozen: false, t: null,
                  commands: scene.commands.length, actions: anim.actions.length };
    if (hash.t !== undefined) {
      document.body.classList.add("frozen");
      anim.pause();
      state.frozen = true;
      state.t = seek(hash.t);
      // world positions of the animated nodes, for tests
      state.positions = {};
      viewer.scene.updateMatrixWorld(true);
      anim.actions.forEach(function (a) {
        var o = a.getRoot(), v = THREE_Vector(o);
        if (v) state.positions[o.name || String(o.id)] = v;
      });
    }
    window.bikePin = { viewer: viewer, info: info, seek: seek, state: state,
                       play: function () { anim.play(); }, pause: function () { anim.pause(); } };
    status.textContent = JSON.stringify(state);
  } catch (e) {
    status.textContent = JSON.stringify({ ready: false, error: String(e && e.stack || e) });
    throw e;
  }
})();
