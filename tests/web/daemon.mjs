// A real poreflowd for the page's tests: its own data directory and SQLite file, a free port on
// 127.0.0.1, stopped with SIGTERM.
import {spawn} from 'node:child_process';
import {existsSync, mkdtempSync, openSync, readFileSync, rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';
import {setTimeout as sleep} from 'node:timers/promises';

export async function startDaemon({token = '', workers = 1} = {}) {
  const binary = process.env.POREFLOWD;
  if (!binary) throw new Error('POREFLOWD must name the poreflowd binary');
  const data = mkdtempSync(join(tmpdir(), 'poreflow-web-'));
  const args = ['--listen', '127.0.0.1:0', '--data', data, '--workers', String(workers), '--progress-every', '0.3'];
  if (token) args.push('--token', token);
  const log = openSync(join(data, 'poreflowd.log'), 'a');
  const child = spawn(binary, args, {stdio: ['ignore', log, log]});
  const exited = new Promise((resolve) => child.on('exit', (code, signal) => resolve({code, signal})));
  const urlFile = join(data, 'poreflowd.url');
  for (let k = 0; k < 300; ++k) {
    await sleep(100);
    if (child.exitCode !== null) throw new Error(`poreflowd exited: ${readFileSync(join(data, 'poreflowd.log'), 'utf8')}`);
    if (!existsSync(urlFile)) continue;
    const url = readFileSync(urlFile, 'utf8').trim().replace(/\/$/, '');
    try {
      if ((await fetch(`${url}/api/v1/healthz`)).ok)
        return {
          url,
          data,
          api: async (path) => (await fetch(`${url}/api/v1${path}`)).json(),
          post: async (path, body) => (await fetch(`${url}/api/v1${path}`, {method: 'POST', body: JSON.stringify(body),
            headers: {'Content-Type': 'application/json', ...(token ? {Authorization: `Bearer ${token}`} : {})}})).json(),
          async stop() {
            child.kill('SIGTERM');
            const status = await exited;
            rmSync(data, {recursive: true, force: true});
            return status;
          },
        };
    } catch {
      // not listening yet
    }
  }
  child.kill('SIGKILL');
  throw new Error('poreflowd did not answer within 30 s');
}
