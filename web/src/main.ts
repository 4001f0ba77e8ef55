// Entry point of the page: starts the fit worker (it loads the WASM core while the page sets
// up), records main-thread long tasks from the start, builds the app, wires the panels,
// exposes the test hook when the browser tests ask for it (`?test-hook` in the URL) and loads
// the autosave or the demo.
import './ui/style.css';
import { App } from './app/app';
import { bindPanels } from './app/panels';
import { bindMyBody } from './app/my_body';
import { installTestHook, TEST_HOOK_FLAG } from './app/test_hook';
import { byId } from './ui/dom';
import { createFitWorker } from './worker/fit_client';

const worker = createFitWorker();
performance.mark('gf:worker-started');
const app = new App(byId('view'), worker);
try {
  new PerformanceObserver((list) => {
    for (const e of list.getEntries()) app.perf.longTasks.push({ start: e.startTime, duration: e.duration });
  }).observe({ type: 'longtask', buffered: true });
} catch {
  // No long-task timing in this browser: only the measurements miss it.
}
performance.mark('gf:app-created');
bindPanels(app);
bindMyBody(app, document.querySelector<HTMLElement>('aside.panel.left') ?? document.body);
if (new URLSearchParams(location.search).has(TEST_HOOK_FLAG)) installTestHook(app);
window.addEventListener('beforeunload', () => void app.autosave.flush());
void app.start();
