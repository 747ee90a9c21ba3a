// Renders every math string of a JSON list (read from stdin) with KaTeX: items are strings (display math)
// or {"tex": ..., "display": true|false}. Prints one JSON line per failure ({index, message}) and exits 1
// if there was any, 0 otherwise. With --html, prints instead one JSON line per item: {index, html}, the
// rendered HTML (for turning a page into a picture). Install with: npm install --prefix tests
import katex from "katex";

let input = "";
process.stdin.setEncoding("utf8");
for await (const chunk of process.stdin) input += chunk;

const html = process.argv.includes("--html");
const items = JSON.parse(input);
let failures = 0;
items.forEach((item, index) => {
  const tex = typeof item === "string" ? item : item.tex;
  const displayMode = typeof item === "string" ? true : item.display !== false;
  try {
    const out = katex.renderToString(tex, { displayMode, throwOnError: true, strict: "error" });
    if (html) console.log(JSON.stringify({ index, html: out }));
  } catch (error) {
    failures += 1;
    console.log(JSON.stringify({ index, message: String(error.message ?? error) }));
  }
});
console.error(`katex ${katex.version}: ${items.length} formulas, ${failures} failures`);
process.exitCode = failures ? 1 : 0; // not process.exit(): that can cut piped output short
