// What both replay pages share: the test hooks on #status (script errors,
// blocked fetches), the page's metadata and data, and a clock that runs on
// animation frames with a timer as a fallback where frames do not run (a
// background tab, a headless browser). `replay::page` puts this script into
// both pages.
const broth = {
  // Starts the hooks and returns { status, meta, bytes }.
  open() {
    const status = document.getElementById("status");
    let cspViolations = 0;
    const errors = [];
    document.addEventListener("securitypolicyviolation", (e) => { cspViolations++; status.dataset.cspViolations = String(cspViolations); status.dataset.blocked = e.blockedURI || ""; });
    window.addEventListener("error", (e) => { errors.push(String(e.message)); status.dataset.error = errors.join("; "); });
    status.dataset.cspViolations = "0";
    status.dataset.error = "";
    const meta = JSON.parse(document.getElementById("broth-meta").textContent);
    const raw = atob(document.getElementById("broth-data").textContent.trim());
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return { status, meta, bytes };
  },
  // A scheduler of `tick(now)`: each call of the returned function asks for
  // one tick, at the next animation frame or after 50 ms, whichever comes first.
  clock(tick) {
    let pending = false;
    return function schedule() {
      if (pending) return;
      pending = true;
      let done = false;
      const run = () => { if (!done) { done = true; pending = false; tick(performance.now()); } };
      requestAnimationFrame(run);
      setTimeout(run, 50);
    };
  },
};
