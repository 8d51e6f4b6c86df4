// `make viewer`: viewer.mjs and three.js into one script (viewer.js), minified, three.js's
// licence kept, for the run pages to embed.
import { build } from "esbuild";

await build({
  entryPoints: [new URL("viewer.mjs", import.meta.url).pathname],
  bundle: true,
  minify: true,
  format: "iife",
  target: "es2020",
  legalComments: "eof",
  outfile: new URL("viewer.js", import.meta.url).pathname,
  logLevel: "warning",
});
