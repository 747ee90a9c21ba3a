// Renders every math string of a JSON list (read from stdin) with KaTeX in display mode.
// Prints one JSON line per failure ({index, message}) and exits 1 if there was any, 0 otherwise.
// Used by tests/test_documents.py to check the $$ blocks of the Markdown documents (GitHub renders
// math with a KaTeX/MathJax-compatible subset). Install with: npm install --prefix tests
import katex from "katex";

let input = "";
process.stdin.setEncoding("utf8");
for await (const chunk of process.stdin) input += chunk;

const formulas = JSON.parse(input);
let failures = 0;
formulas.forEach((tex, index) => {
  try {
    katex.renderToString(tex, { displayMode: true, throwOnError: true, strict: "error" });
  } catch (error) {
    failures += 1;
    console.log(JSON.stringify({ index, message: String(error.message ?? error) }));
  }
});
console.error(`katex ${katex.version}: ${formulas.length} formulas, ${failures} failures`);
process.exit(failures ? 1 : 0);
