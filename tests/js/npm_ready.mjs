// Shared by the checks: exit with js:npm_install's "skipped: npm registry ..." line (a
// ctest skip) when it found the registry unreachable, instead of failing on a missing module.
import fs from 'fs';
import path from 'path';

export function exitUnlessNpmPackages(prefix) {
  const marker = path.join(prefix, 'npm-unavailable.txt');
  if (!fs.existsSync(marker)) return;
  console.log(fs.readFileSync(marker, 'utf8').trim());
  process.exit(0);
}
