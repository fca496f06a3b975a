// Checks a decoded JSON message against an official Foxglove JSON Schema (@foxglove/schemas):
// the subset those schemas use (object/properties/required, array/items, number, integer,
// string with base64 contentEncoding, boolean, oneOf of consts for enums). Returns the faults.
export function schemaFaults(value, schema, where = "") {
  const faults = [];
  const at = where || schema.title || "message";
  if (schema.oneOf) {
    if (!schema.oneOf.some((s) => s.const === value)) faults.push(`${at}: ${value} not in enum`);
    return faults;
  }
  const types = Array.isArray(schema.type) ? schema.type : [schema.type];
  const ok = types.some((t) => {
    switch (t) {
      case "object": return value !== null && typeof value === "object" && !Array.isArray(value);
      case "array": return Array.isArray(value);
      case "number": return typeof value === "number" && Number.isFinite(value);
      case "integer": return Number.isInteger(value);
      case "string": return typeof value === "string";
      case "boolean": return typeof value === "boolean";
      default: return true;
    }
  });
  if (!ok) return [`${at}: expected ${types.join("|")}, got ${JSON.stringify(value)?.slice(0, 40)}`];
  if (schema.minimum !== undefined && value < schema.minimum) faults.push(`${at}: below minimum`);
  if (schema.maximum !== undefined && value > schema.maximum) faults.push(`${at}: above maximum`);
  if (schema.contentEncoding === "base64" && !/^[A-Za-z0-9+/]*={0,2}$/.test(value)) {
    faults.push(`${at}: not base64`);
  }
  if (types.includes("object") && schema.properties) {
    for (const key of schema.required ?? []) {
      if (!(key in value)) faults.push(`${at}.${key}: missing`);
    }
    for (const [key, v] of Object.entries(value)) {
      const sub = schema.properties[key];
      if (!sub) faults.push(`${at}.${key}: not in the schema`);
      else faults.push(...schemaFaults(v, sub, `${at}.${key}`));
    }
  }
  if (types.includes("array") && schema.items) {
    value.forEach((v, i) => faults.push(...schemaFaults(v, schema.items, `${at}[${i}]`)));
  }
  return faults;
}
